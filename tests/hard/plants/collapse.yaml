# Hard scene 5: the gas flow switched off at once under a bubbling bed (t = 0.15 s): the bed
# collapses onto the distributor.
name: hard_collapse
extends: demo
description: Hard scene - gas switched off at once under a fluidized bed
gas_inlets:
  - name: air_grid
    schedule_mode: steps
    schedule:
      - {time: 0 s, mass_flow: 5.5 g/s}
      - {time: 0.15 s, mass_flow: 0 kg/s}
numerics:
  cell_size: 2 cm                       # 5 x 5 x 15 cells: the kernels of the tiny demo (tests/tiny.py)
  n_parcels: 2000
  parcel_capacity: 2450                 # the tiny demo's store, so no kernel is compiled anew
  end_time: 0.35 s
  averaging_start: 0.1 s
  output_interval: 0.05 s
  checkpoint_interval: 0.1 s
