# Hard scene 9b: cold gas on hot solids: a bed at 1000 K fluidized by air at 300 K: the gas in
# the bed heats by 700 K within millimetres of the distributor, the solids cool.
name: hard_cold_gas_hot_solids
extends: demo
description: Hard scene - air at 300 K into a bed at 1000 K
gas_inlets:
  - name: air_grid
    temperature: 300 K
initial_bed:
  temperature: 1000 K
physics:
  effects: [heat_transfer]
numerics:
  cell_size: 2 cm
  n_parcels: 2000
  parcel_capacity: 2450
  end_time: 0.3 s
  averaging_start: 0.1 s
  output_interval: 0.05 s
  checkpoint_interval: 0.1 s
