# Hard scene 1: a bed packed above close pack at the start (0.68 against eps_cp 0.6): the
# packing correction must relax it below close pack + 0.02 within 0.1 s, and keep it there.
name: hard_overpacked
extends: demo
description: Hard scene - initial bed at solids fraction 0.68, above close pack
initial_bed:
  height: 0.08 m
  solids_fraction: 0.68
gas_inlets:
  - name: air_grid
    pressure: 102.66 kPa
numerics:
  cell_size: 2 cm                       # 5 x 5 x 15 cells: the kernels of the tiny demo (tests/tiny.py)
  n_parcels: 2000
  parcel_capacity: 2450                 # the tiny demo's store, so no kernel is compiled anew
  end_time: 0.3 s
  averaging_start: 0.1 s
  output_interval: 0.05 s
  checkpoint_interval: 0.1 s
