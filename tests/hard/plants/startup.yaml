# Hard scene 4: start-up from a defluidized bed at close pack, the full gas flow (about 5 u_mf)
# switched on at t = 0.
name: hard_startup
extends: demo
description: Hard scene - defluidized packed bed, full flow on at t = 0
initial_bed:
  solids_fraction: 0.6
gas_inlets:
  - name: air_grid
    superficial_velocity: 0.9 m/s
    pressure: 102.65 kPa
numerics:
  cell_size: 2 cm                       # 5 x 5 x 15 cells: the kernels of the tiny demo (tests/tiny.py)
  n_parcels: 2000
  parcel_capacity: 2450                 # the tiny demo's store, so no kernel is compiled anew
  end_time: 0.3 s
  averaging_start: 0.1 s
  output_interval: 0.05 s
  checkpoint_interval: 0.1 s
