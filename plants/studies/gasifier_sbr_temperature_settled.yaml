# The gasifier's SBR x temperature directions (physics.md 6b; the MFiX study found the H2
# share rising with SBR while CO falls, and both rising with temperature), each case started
# from the settled 20 s run instead of an empty bed (its char inventory and temperatures
# built up), then 6 s at the case's inlet split and wall/gas temperature, averaged over the
# last 4 s. Make the settled run first:
#   reactor-designer run gasifier_rapagna60 --out runs/gasifier
# SBR is set by the H2O/N2 split at fixed total flow (20 wt% H2O is SBR 1.0), the gas
# composition answering within the gas's residence time (well under a second). The bed
# temperature is set by the inlet gas and the walls, but the bed starts from the settled
# state (1019 K against walls at 1043 K) and follows slowly: measured, 6 K of the 50 K step
# in 6 s. So the temperature cases show the direction of a change, not its size; the
# from-empty study (gasifier_sbr_temperature.yaml, 20 s a case, about an hour each on
# 2 cores) gives the settled values.
name: gasifier_sbr_temperature_settled
description: Rapagna gasifier from the settled 20 s bed - SBR 0.8, 1.0, 1.2 and bed temperature 720, 770, 820 degC, 6 s a case
plant: gasifier_rapagna60
init_from: ../../runs/gasifier
end_time: 6 s
set: {numerics.averaging_start: 2 s}
cases:
  - {name: sbr08_t770, set: {gas_inlets.fluidizing_gas.mass_fractions: "{H2O: 0.16, N2: 0.84}"}}
  - {name: sbr10_t770, set: {gas_inlets.fluidizing_gas.mass_fractions: "{H2O: 0.20, N2: 0.80}"}}
  - {name: sbr12_t770, set: {gas_inlets.fluidizing_gas.mass_fractions: "{H2O: 0.24, N2: 0.76}"}}
  - {name: sbr10_t720, set: {gas_inlets.fluidizing_gas.temperature: 993.15 K, vessel.walls.temperature: 993.15 K}}
  - {name: sbr10_t820, set: {gas_inlets.fluidizing_gas.temperature: 1093.15 K, vessel.walls.temperature: 1093.15 K}}
reference: sbr10_t770
outputs: [pressure_drop_Pa, bed_temperature_K, bed_char_kg, h2_co_ratio, carbon_conversion,
          gas_yield_Nm3_per_kg_biomass, product_gas_dry_n2_free_mole_fractions.H2,
          product_gas_dry_n2_free_mole_fractions.CO, product_gas_dry_n2_free_mole_fractions.CO2,
          product_gas_dry_n2_free_mole_fractions.CH4]
