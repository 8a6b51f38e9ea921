# Hard scene 12 (CGHS and DEM): the demo bed with the collision parameters at their extremes;
# the suite sets materials.glass_beads.restitution to 1.0 and 0.01 and friction to 0 and 1.
name: hard_restitution_friction
extends: demo
description: Hard scene - restitution 1 and near 0, friction 0 and 1 (collision models)
numerics:
  cell_size: 2 cm
  n_parcels: 2000
  parcel_capacity: 2450
  end_time: 0.3 s
  averaging_start: 0.1 s
  output_interval: 0.05 s
  checkpoint_interval: 0.1 s
