# Industrial FCC regenerator of the NETL CGHS study (boundary data of Chang et al. 2013,
# I&ECR 52). The vessel drawing was not available: the vessel is REPRESENTATIVE, sized from
# the study's own boundary conditions (physics.md 7).
name: fcc_regenerator_industrial
kind: fcc_regenerator
extends: fcc_regenerator
description: Industrial FCC regenerator (NETL CGHS study, Chang et al. 2013 inlets), 22.7 kg/s catalyst, representative vessel
sources:
  - ref: physics.md 6a (Chang et al. 2013, I&ECR 52, as set up in the NETL CGHS study)
    covers: gas_inlets (air 3.17 kg/s at 573 K, composition; carrier gas 0.5 m/s, 140 kPa, 735 K), outlets (140 kPa), solids_inlets (22.7 kg/s at 753 K, C 0.900 wt%, H 0.072 wt%, voidage 0.9), solids_outlets (22.7 kg/s), averaging 500-1000 s
    basis: literature
  - ref: physics.md 7
    covers: vessel (2.9 m bed 0-8 m, cone 8-10 m, 4.0 m freeboard 10-20 m), port heights and sizes, flue outlet 1.6 m, cyclone return at z = 2.5 m, inventory 13.5 t, catalyst (1500 kg/m^3, lognormal d50 70 um gsd 1.5, 1.1 kJ/(kg K), e 0.9)
    basis: representative
  - ref: physics.md 7
    covers: initial_bed temperature (1020 K) and carbon on catalyst (regenerated value); kinetics constants (verify against the originals)
    basis: assumed
  - ref: physics.md 6a
    covers: gas_inlets.air_grid.pressure (160 kPa at the bottom is a result of the study, declared here to cross-check the bed weight)
    basis: literature

gas_inlets:
  - name: air_grid
    mass_flow: 3.17 kg/s                # 0.495 m/s at 573 K and 160 kPa over the 2.9 m bed
    temperature: 573 K
    pressure: 160 kPa
    mass_fractions: {O2: 0.2320, CO2: 0.0005, CO: 0.0, H2O: 0.0, N2: 0.7675}
  - name: spent_lift
    velocity: 0.5 m/s
    pressure: 140 kPa
    temperature: 735 K
    mass_fractions: {O2: 0.0212, CO2: 0.2617, CO: 0.0093, H2O: 0.0416, N2: 0.6662}

outlets:
  - name: flue_gas
    pressure: 140 kPa

solids_inlets:
  - name: spent_catalyst
    mass_flow: 22.7 kg/s
    temperature: 753 K
    composition: {C: 0.00900, H: 0.00072}
    voidage: 0.9

solids_outlets:
  - name: regenerated_catalyst
    mode: mass_flow                     # --set solids_outlets.regenerated_catalyst.mode=level_control
    mass_flow: 22.7 kg/s
    pressure: 140 kPa

initial_bed:
  mass: 13.5 t                          # weight per area = the 20 kPa between inlet and outlet
  solids_fraction: 0.333
  temperature: 1020 K

physics:
  solids_model: mppic                   # or --set physics.solids_model=cghs --set physics.cghs.e_cgp=0.14
  # drag: the template's gao2018 (physics.md 3) holds no uniform bed at this plant's 0.88 m/s
  # (`reactor-designer bed-support fcc_regenerator_industrial`): the bed lifts and the air
  # bypasses it in fast channels. --set physics.drag.model=sarkar2016 holds one at 0.19
  # solids fraction (README, "What limits the FCC's dt at 10 cm").

# Default resolution: runs on 2 CPU cores (see README "FCC regenerator" for its cost). The
# overnight figure uses the template's resolution instead:
#   --set numerics.cell_size="10 cm" --set numerics.n_parcels=1500000 --set numerics.dt_max="5 ms"
# (cells of 0.1 m, 1.5e6 parcels).
numerics:
  cell_size: 40 cm                      # 10 x 10 x 50 cells
  n_parcels: 5000                       # about 2.7 kg of catalyst per parcel
  dt_max: 10 ms
  end_time: 1000 s
  averaging_start: 500 s                # the study averaged 500 s to 1000 s
  output_interval: 1 s
  checkpoint_interval: 25 s
