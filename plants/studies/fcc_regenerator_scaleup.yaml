# Scale-up study of the industrial FCC regenerator (not a plant: `list` skips this folder).
# Run: reactor-designer study plants/studies/fcc_regenerator_scaleup.yaml --out runs/fcc_scaleup
# Each case runs the plant's default resolution (0.4 m cells, 5000 parcels, about 9 wall s
# per simulated s on 2 cores for the 2.9 m vessel) for 60 s; the table gives Glicksman's
# groups per case and their departure from the reference (the plant as it is: 2.9 m bed,
# 0.5 m/s). The diameter changes with the cone's bottom and the inventory (13.5 t x
# (D / 2.9 m)^2: the same static bed height); each new diameter is a new grid, compiled once.
name: fcc_regenerator_scaleup
description: FCC regenerator - dense-bed diameter 2.9, 4.0, 5.5 m x superficial velocity 0.5, 0.7, 0.9 m/s
plant: fcc_regenerator_industrial
end_time: 60 s
set:
  numerics.averaging_start: 30 s
vary:
  diameter:
    - {vessel.sections.dense_bed.diameter: 2.9 m, vessel.sections.transition.d_bottom: 2.9 m, initial_bed.mass: 13.5 t}
    - {vessel.sections.dense_bed.diameter: 4.0 m, vessel.sections.transition.d_bottom: 4.0 m, initial_bed.mass: 25.7 t}
    - {vessel.sections.dense_bed.diameter: 5.5 m, vessel.sections.transition.d_bottom: 5.5 m, initial_bed.mass: 48.6 t}
  gas_inlets.air_grid.superficial_velocity: [0.5 m/s, 0.7 m/s, 0.9 m/s]
reference: case_000
outputs: [pressure_drop_Pa, pressure_drop_std_Pa, bed_height_m, solids_inventory_kg, entrainment_kg_s,
          dense_bed_temperature_K, flue_gas_dry_mole_fractions.O2, flue_gas_dry_mole_fractions.CO2]
