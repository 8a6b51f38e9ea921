# Template: an FCC regenerator. A turbulent bed of equilibrium catalyst (Geldart A) burns
# the coke of spent catalyst in air; cyclones return entrained catalyst to the bed.
# Plants extend it (see plants/fcc_regenerator_industrial.yaml) and override what differs.
name: fcc_regenerator
kind: fcc_regenerator
description: FCC regenerator archetype - coke burn-off in a turbulent bed of equilibrium catalyst, cyclone return on
sources:
  - ref: physics.md 7
    covers: vessel layout (dense bed, cone, freeboard), catalyst, default kinetics
    basis: representative

vessel:
  sections:
    - {name: dense_bed, shape: cylinder, diameter: 2.9 m, height: 8 m}
    - {name: transition, shape: cone, d_bottom: 2.9 m, d_top: 4.0 m, height: 2 m}
    - {name: freeboard, shape: cylinder, diameter: 4.0 m, height: 10 m}
  walls: {velocity: no_slip, thermal: adiabatic}     # species: zero flux at walls

gas:                                    # gas filling the vessel at the start (flue-gas-like)
  mole_fractions: {N2: 0.80, O2: 0.02, CO2: 0.16, H2O: 0.02}

gas_inlets:
  - name: air_grid                      # distributor over the whole bottom
    location: bottom
    mass_flow: 3.0 kg/s
    temperature: 300 degC
    pressure: 160 kPa                   # expected (a result of the run): outlet + bed weight
    mass_fractions: {O2: 0.232, N2: 0.768}
  - name: spent_lift                    # carrier gas arriving with the spent catalyst
    location: {at: wall, z: 3.0 m, azimuth: 0 deg, diameter: 0.6 m}
    velocity: 0.5 m/s
    pressure: 140 kPa
    temperature: 735 K
    mole_fractions: {N2: 0.79, O2: 0.21}

outlets:
  - name: flue_gas                      # cyclone inlets lumped into one central disc
    location: {at: top, diameter: 1.6 m}
    pressure: 140 kPa

solids_inlets:
  - name: spent_catalyst
    location: {at: wall, z: 3.0 m, azimuth: 0 deg, diameter: 0.6 m}
    material: ecat
    mass_flow: 20 kg/s
    temperature: 480 degC
    composition: {C: 0.009, H: 0.0007}  # coke on spent catalyst, mass fractions
    voidage: 0.9
    carrier_gas: spent_lift

solids_outlets:
  - name: regenerated_catalyst          # standpipe on the opposite wall
    location: {at: wall, z: 1.0 m, azimuth: 180 deg, diameter: 0.6 m}
    mode: mass_flow                     # or level_control (withdraw what holds the inventory)
    mass_flow: 20 kg/s
  - name: cyclones                      # on by default: without it the bed drains in minutes
    location: {at: top, diameter: 1.6 m}
    mode: cyclone_return
    return_to: [0 m, 0 m, 2.5 m]        # dipleg exit near the axis

materials:
  - name: ecat                          # equilibrium FCC catalyst, Geldart A
    density: 1500 kg/m^3
    size: {lognormal: {d50: 70 um, gsd: 1.5, bins: 8}}
    heat_capacity: 1.1 kJ/(kg*K)
    sphericity: 1.0
    restitution: 0.9
    friction: 0.3

initial_bed:
  material: ecat
  mass: 13.5 t
  solids_fraction: 0.333                # 500 kg/m^3 bulk: a dense bed about 4 m tall
  temperature: 1020 K                   # start near the steady state
  composition: {C: 0.0005, H: 0.00003}  # near the regenerated value
  placement: random

physics:
  solids_model: mppic                   # or cghs (NETL's study), with cghs.e_cgp set: at the W of a
                                        # whole vessel (1e7-1e8) M5 has no answer and floors it
  drag: {model: gao2018}                # Geldart A on coarse cells: filtered drag
  effects: [species, heat_transfer, coke_combustion]   # coke_combustion burns coke and CO (the afterburn)
  cghs: {scaling: M5, e_floor: 0.05}    # or set e_cgp directly (NETL used 0.14 at W = 1000)
  # for --set physics.solids_model=dem (assumed, representative): linear springs for the coarse
  # parcels (about 2.7 kg, spheres of 0.19 m at 5000 parcels), stiff enough that a parcel's
  # overlap under the dense bed's weight (~2e4 Pa on its cross-section) stays below 1 % of its size
  dem: {contact: linear, k_n: 3.0e5 N/m, e: 0.9, mu: 0.3, steps_per_collision: 20}
  mppic: {P_s: 1 Pa, b: 3, eps_cp: 0.6, eps_reg: 1.0e-8, e_correction: 0.85, e_wall: 0.9}
  gravity: 9.80665 m/s^2
  kinetics:                             # every constant here so users can change it (physics.md 7; verify)
    coke_carbon_burn:                   # dC/dt = -k_C C p_O2, k_C = A exp(-T_a / T)
      A_per_atm_s: 1.069e8
      T_a_K: 18889
      source: Weisz & Goodwin 1966 (J. Catal. 6) as used by Han & Chung 2001 (Chem. Eng. Sci. 56)
    coke_hydrogen_burn:                 # same form, k_H = ratio * k_C
      ratio_to_carbon: 3.0
      source: regenerator models (2 to 4 times k_C)
    surface_co_co2:                     # CO/CO2 = A exp(-T_a / T)
      A: 2500
      T_a_K: 6240
      source: Arthur 1951 (Trans. Faraday Soc. 47)
    co_oxidation:                       # r = A exp(-T_a/T) [CO][O2]^0.5[H2O]^0.5, kmol m^-3 s^-1
      A_kmol: 1.3e11
      T_a_K: 15100
      order_O2: 0.5
      order_H2O: 0.5
      source: Howard, Williams & Fine 1973 (Proc. Combust. Inst. 14)

numerics:
  cell_size: 10 cm
  n_parcels: 1500000                    # about 4e7 particles per CGP (a 2.4 cm sphere)
  end_time: 1000 s
  averaging_start: 500 s
  dt_initial: 1.0e-4 s
  dt_min: 1.0e-7 s
  dt_max: 5.0e-3 s
  # the gas convection beyond a face Courant number of 0.9 point-implicit, so that a few
  # cells of fast gas (channels of 20-50 m/s at 10 cm cells) do not set the whole step
  # (README "What limits the FCC's dt at 10 cm")
  implicit_convection: true
  cfl: 2
  max_temperature_step: 5 K
  output_interval: 1 s
  checkpoint_interval: 50 s
  seed: 0
