# Template: a laboratory bubbling fluidized bed (cold flow, air at room conditions).
# Plants extend it and override what differs; every value carries its unit.
name: bubbling_bed
kind: bubbling_bed
description: Lab bubbling bed, cold flow; cylinder 0.15 m x 0.6 m, Geldart B glass beads in air
sources:
  - ref: template defaults
    covers: every value (a generic starting point, not a measured case)
    basis: representative

vessel:
  sections:
    - {name: column, shape: cylinder, diameter: 0.15 m, height: 0.6 m}
  walls: {velocity: no_slip, thermal: adiabatic}

gas_inlets:
  - name: air_grid                      # uniform distributor over the whole bottom
    location: bottom
    superficial_velocity: 0.45 m/s      # about 2.5 u_mf of 0.5 mm glass beads
    temperature: 20 degC
    mole_fractions: {N2: 0.79, O2: 0.21}

outlets:
  - name: top
    location: top
    pressure: 101.325 kPa

materials:
  - name: glass_beads
    density: 2500 kg/m^3
    size: {mono: 500 um}
    heat_capacity: 840 J/(kg*K)
    sphericity: 1.0
    restitution: 0.9
    friction: 0.3

initial_bed:
  material: glass_beads
  height: 0.15 m
  solids_fraction: 0.56
  temperature: 20 degC
  placement: lattice

physics:
  solids_model: mppic
  drag: gidaspow                        # Geldart B on cells of tens of particle diameters
  effects: []                           # cold flow: gas + parcels + drag only
  mppic: {P_s: 1 Pa, b: 3, eps_cp: 0.6, eps_reg: 1.0e-8, e_correction: 0.85, e_wall: 0.9}
  cghs: {scaling: M5, e_floor: 0.05}
  gravity: 9.80665 m/s^2

numerics:
  cell_size: 1 cm
  n_parcels: 50000
  end_time: 5 s
  averaging_start: 2 s
  dt_initial: 1.0e-4 s
  dt_min: 1.0e-7 s
  dt_max: 2.0e-3 s
  cfl: 0.5
  output_interval: 0.05 s
  checkpoint_interval: 1 s
  pressure_tolerance: 1.0e-8
  seed: 0
