# Template: a gas-solid vortex unit (centrifugal fluidized bed). A flat cylindrical chamber
# with its axis vertical; gas enters through narrow tangential wall slots and leaves through
# a central outlet; the solids form a rotating bed at the outer wall. The slots are narrower
# than any sensible cell: the solver models them as mass and momentum sources at the wall.
name: vortex_unit
kind: vortex_unit
description: Gas-solid vortex unit archetype - flat chamber, tangential wall slots, central gas outlet
sources:
  - ref: template defaults (layout of physics.md 6e)
    covers: every value (a generic starting point)
    basis: representative

vessel:
  sections:
    - {name: chamber, shape: cylinder, diameter: 80 mm, height: 15 mm}
  walls: {velocity: no_slip, thermal: adiabatic}

gas_inlets:
  - name: slots
    location: {at: wall, z: 7.5 mm, azimuth: 0 deg, count: 8, width: 1 mm, height: 15 mm, angle_to_tangent: 10 deg}
    normal_flow: 40 Nm3/h               # total over all slots
    temperature: 293 K
    mole_fractions: {N2: 0.79, O2: 0.21}

outlets:
  - name: exhaust
    location: {at: top, diameter: 30 mm}   # central outlet, r = 15 mm
    pressure: 106 kPa

materials:
  - name: aluminium
    density: 2700 kg/m^3
    size: {mono: 500 um}
    heat_capacity: 900 J/(kg*K)
    youngs_modulus: 5 MPa
    poisson_ratio: 0.45
    restitution: 0.97
    friction: 1.0

initial_bed:
  material: aluminium
  mass: 10.7 g
  solids_fraction: 0.5
  temperature: 293 K
  placement: random

physics:
  solids_model: dem
  drag: gidaspow
  dem: {contact: hertz, youngs_modulus: 5 MPa, poisson_ratio: 0.45, e: 0.97, mu: 1.0, e_wall: 0.3, mu_wall: 0.6}

numerics:
  cell_size: [2 mm, 2 mm, 1.5 mm]       # 40 x 40 x 10 cells
  parcel_weight: 1
  end_time: 1 s
  averaging_start: 0.5 s
  dt_initial: 1.0e-6 s
  dt_min: 1.0e-9 s
  dt_max: 2.0e-5 s
  output_interval: 0.005 s
  checkpoint_interval: 0.1 s
