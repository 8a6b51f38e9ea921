# Hard scene 2: a 50 m/s jet through one 2 x 2 cm nozzle in the middle of the bottom, into a
# dense bed (the rest of the bottom closed).
name: hard_jet
extends: demo
description: Hard scene - 50 m/s jet into a dense bed
gas_inlets:
  - name: air_grid
    location: {at: bottom, width: 2 cm, depth: 2 cm}
    velocity: 50 m/s
numerics:
  cell_size: 2 cm                       # 5 x 5 x 15 cells: the kernels of the tiny demo (tests/tiny.py)
  n_parcels: 2000
  parcel_capacity: 2450                 # the tiny demo's store, so no kernel is compiled anew
  end_time: 0.2 s
  averaging_start: 0.1 s
  output_interval: 0.05 s
  checkpoint_interval: 0.1 s
