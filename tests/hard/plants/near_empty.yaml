# Hard scene 6a: a near-empty vessel: a 4 mm layer held by six parcels.
name: hard_near_empty
extends: demo
description: Hard scene - a handful of parcels in the vessel
initial_bed:
  height: 4 mm
gas_inlets:
  - name: air_grid
    pressure: 101.38 kPa
numerics:
  cell_size: 2 cm                       # 5 x 5 x 15 cells: the kernels of the tiny demo (tests/tiny.py)
  n_parcels: 6
  parcel_capacity: 2450                 # the tiny demo's store, so no kernel is compiled anew
  end_time: 0.3 s
  averaging_start: 0.1 s
  output_interval: 0.05 s
  checkpoint_interval: 0.1 s
