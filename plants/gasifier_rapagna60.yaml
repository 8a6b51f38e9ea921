# Rapagna's 60 mm lab gasifier as set up in MFiX (CFD-DEM vs MP-PIC study, 2021): a
# quasi-2-D slice 60 mm wide and one cell (1.1 mm, the largest particle) deep. Flows are
# per slice. Studies vary the steam/biomass ratio (0.8, 1.0, 1.2: change the H2O/N2 split
# at fixed total mass flow) and the bed temperature (720, 770, 820 degC: initial bed, gas
# and walls together), e.g. --set gas_inlets.fluidizing_gas.mass_fractions="{H2O: 0.16, N2: 0.84}".
name: gasifier_rapagna60
kind: gasifier
extends: gasifier
description: Rapagna 60 mm biomass gasifier, quasi-2-D slice (60 x 1.1 x 750 mm), steam/biomass 1, 1043 K, 20 s
sources:
  - ref: physics.md 6b (MFiX set-up of Rapagna's 60 mm bed)
    covers: slice geometry and grid (12 x 150 x 1, 5 mm cells), gas 4.1665e-5 kg/s (20 wt% H2O) at 1043 K, biomass 30 g/h at 298 K through a side port 100 mm up, sand 1 mm 2640 kg/m^3, bed 132.6 mm at 0.411, eps_cp 0.61, 1 atm outlet, MP-PIC and DEM parameters, time steps, 20 s
    basis: study_setup
  - ref: physics.md 5
    covers: almond shell composition, species properties, kinetics R0-R5
    basis: literature
  - ref: assumed here
    covers: side-port size (one cell tall, full slice depth), sand heat capacity, bulk biomass heat capacity, averaging window from 10 s, drag law (Gidaspow)
    basis: assumed

vessel:
  sections:
    - {name: column, shape: box, width: 60 mm, depth: 1.1 mm, height: 750 mm}
  walls: {thermal: fixed_temperature, temperature: 1043 K}

gas_inlets:
  - name: fluidizing_gas
    mass_flow: 4.1665e-5 kg/s           # per slice; about 2.1 m/s superficial, some 6 u_mf
    temperature: 1043 K
    mass_fractions: {H2O: 0.2, N2: 0.8}

outlets:
  - name: product_gas
    pressure: 1 atm

solids_inlets:
  - name: biomass_feed
    location: {at: wall, z: 100 mm, side: x-, width: 1.1 mm, height: 5 mm}
    mass_flow: 8.333e-6 kg/s            # 30 g/h per slice
    temperature: 298 K

initial_bed:
  height: 132.6 mm                      # about 7000 sand grains
  solids_fraction: 0.411
  temperature: 1043 K

numerics:
  cell_size: [5 mm, 1.1 mm, 5 mm]       # 12 x 1 x 150 cells
  parcel_weight: 1
  end_time: 20 s
