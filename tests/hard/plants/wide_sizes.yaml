# Hard scene 11: an extreme size distribution, d_max / d_min = 20 (50 um to 1 mm), in one bed.
name: hard_wide_sizes
extends: demo
description: Hard scene - size distribution 50 um to 1 mm in one bed
materials:
  - name: glass_beads
    size:
      table: [[50 um, 0.2], [200 um, 0.4], [1 mm, 0.4]]
numerics:
  cell_size: 2 cm                       # 5 x 5 x 15 cells: the kernels of the tiny demo (tests/tiny.py)
  n_parcels: 2000
  parcel_capacity: 2450                 # the tiny demo's store, so no kernel is compiled anew
  end_time: 0.3 s
  averaging_start: 0.1 s
  output_interval: 0.05 s
  checkpoint_interval: 0.1 s
