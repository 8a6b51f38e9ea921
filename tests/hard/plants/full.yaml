# Hard scene 6b: a vessel filled to the top with solids, gas blown through it: the bed has no
# room to expand and solids leave through the outlet.
name: hard_full
extends: demo
description: Hard scene - vessel filled to the top
initial_bed:
  height: 0.3 m
gas_inlets:
  - name: air_grid
    pressure: 105.37 kPa
numerics:
  cell_size: 2 cm                       # 5 x 5 x 15 cells: the kernels of the tiny demo (tests/tiny.py)
  n_parcels: 2000
  parcel_capacity: 2450                 # the tiny demo's store, so no kernel is compiled anew
  end_time: 0.3 s
  averaging_start: 0.1 s
  output_interval: 0.05 s
  checkpoint_interval: 0.1 s
