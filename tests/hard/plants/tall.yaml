# Hard scene 10: a tall vessel (aspect 20: 0.1 x 0.1 x 2 m) holding a 1 m bed, a hydrostatic
# pressure change of 13.5 kPa over it, and a pressure outlet below atmospheric (90 kPa).
name: hard_tall
extends: demo
description: Hard scene - tall vessel (aspect 20), outlet at 90 kPa
vessel:
  sections:
    - {name: column, shape: box, width: 0.1 m, depth: 0.1 m, height: 2 m}
initial_bed:
  height: 1 m
gas_inlets:
  - name: air_grid
    pressure: 103.49 kPa
outlets:
  - name: top
    pressure: 90 kPa
numerics:
  cell_size: 2 cm                       # 5 x 5 x 100 cells
  n_parcels: 2000
  end_time: 0.3 s
  averaging_start: 0.1 s
  output_interval: 0.05 s
  checkpoint_interval: 0.1 s
