# Hard scene 9a: a hot spot: coke (1 wt% C) burning at 1100 K in air (excess O2), the bed and
# the inflow at 1100 K: heat release and oxygen consumption in the first steps.
name: hard_hot_coke_burn
extends: demo
description: Hard scene - coke burn at 1100 K with excess O2
gas_inlets:
  - name: air_grid
    temperature: 1100 K
    mole_fractions: {N2: 0.79, O2: 0.21}
initial_bed:
  temperature: 1100 K
  composition: {C: 0.01, H: 0.0008}
physics:
  effects: [species, heat_transfer, coke_combustion]
  kinetics:                             # as templates/fcc_regenerator.yaml
    coke_carbon_burn: {A_per_atm_s: 1.069e8, T_a_K: 18889, source: "Weisz & Goodwin 1966"}
    coke_hydrogen_burn: {ratio_to_carbon: 3.0, source: "regenerator models"}
    surface_co_co2: {A: 2500, T_a_K: 6240, source: "Arthur 1951"}
    co_oxidation: {A_kmol: 1.3e11, T_a_K: 15100, order_O2: 0.5, order_H2O: 0.5, source: "Howard, Williams & Fine 1973"}
numerics:
  cell_size: 2 cm
  n_parcels: 2000
  parcel_capacity: 2450
  end_time: 0.3 s
  averaging_start: 0.1 s
  output_interval: 0.05 s
  checkpoint_interval: 0.1 s
