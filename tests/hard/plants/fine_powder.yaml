# Hard scene 7: very fine powder (10 um, Geldart C) in 2 cm cells: a drag relaxation time of
# 0.8 ms against steps up to 2 ms (stiff drag at the largest dt), gas at 5 mm/s (below the
# 7.6 mm/s terminal velocity of the powder).
name: hard_fine_powder
extends: demo
description: Hard scene - 10 um Geldart C powder, stiff drag at the largest dt
materials:
  - name: glass_beads
    size: 10 um
gas_inlets:
  - name: air_grid
    superficial_velocity: 5 mm/s
numerics:
  dt_max: 2 ms
  cell_size: 2 cm                       # 5 x 5 x 15 cells: the kernels of the tiny demo (tests/tiny.py)
  n_parcels: 2000
  parcel_capacity: 2450                 # the tiny demo's store, so no kernel is compiled anew
  end_time: 0.3 s
  averaging_start: 0.1 s
  output_interval: 0.05 s
  checkpoint_interval: 0.1 s
