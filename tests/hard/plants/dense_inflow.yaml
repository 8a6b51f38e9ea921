# Hard scene 8: a very dense solids inflow (voidage 0.4) at a high mass flux (0.2 kg/s through
# a 2 x 2 cm wall port: 500 kg/(m^2 s)) into the bubbling bed, withdrawn at the same rate at
# the bottom.
name: hard_dense_inflow
extends: demo
description: Hard scene - dense solids inflow (voidage 0.4) at 500 kg/(m^2 s)
solids_inlets:
  - name: feed
    location: {at: wall, side: x-, z: 0.07 m, width: 2 cm, height: 2 cm}
    material: glass_beads
    mass_flow: 0.2 kg/s
    temperature: 20 degC
    voidage: 0.4
solids_outlets:
  - name: drain
    location: {at: wall, side: x+, z: 0.01 m, width: 2 cm, height: 2 cm}
    mode: mass_flow
    mass_flow: 0.2 kg/s
numerics:
  cell_size: 2 cm
  n_parcels: 2000
  end_time: 0.3 s
  averaging_start: 0.1 s
  output_interval: 0.05 s
  checkpoint_interval: 0.1 s
