# Hard scene 3: parcels as large as a cell (a 2 cm sphere per parcel in 2 cm cells: about one
# parcel per cell of the bed). validate refuses parcels beyond (6 eps_cp / pi)^(1/3) = 1.05 cells.
name: hard_cell_sized_parcels
extends: demo
description: Hard scene - parcels as large as a cell, about one per cell
numerics:
  cell_size: 2 cm                       # 5 x 5 x 15 cells: the kernels of the tiny demo (tests/tiny.py)
  parcel_diameter: 2 cm
  parcel_capacity: 2450                 # the tiny demo's store, so no kernel is compiled anew
  end_time: 0.3 s
  averaging_start: 0.1 s
  output_interval: 0.05 s
  checkpoint_interval: 0.1 s
