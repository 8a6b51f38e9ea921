# Gas-solid vortex unit, 80 mm chamber (physics.md 6e): 8 slots of 1 mm at 10 degrees to the
# tangent, 40 Nm^3/h of air (the jets reach about 95 m/s), 10.7 g of 500 um aluminium
# spheres (60513 particles). Check the torque balance: gas angular momentum in = wall
# friction torque + out.
name: vortex_unit_gsvu80
kind: vortex_unit
extends: vortex_unit
description: Gas-solid vortex unit, 80 mm x 15 mm chamber, 8 slots at 10 deg, 40 Nm3/h air, 10.7 g aluminium spheres
sources:
  - ref: physics.md 6e
    covers: chamber 80 mm x 15 mm with vertical axis, gas outlet r = 15 mm, 8 slots of 1 mm at 10 deg to the tangent, air 293 K 40 Nm^3/h, outlet 106 kPa, aluminium 500 um 2700 kg/m^3, 10.7 g (60513 particles), Hertz Y 5 MPa, Poisson 0.45, e_pp 0.97, e_pw 0.3, mu_pp 1.0, mu_pw 0.6
    basis: literature
  - ref: assumed here
    covers: slot height (the full chamber height), outlet on the top plate, initial placement (a ring on the bottom plate beyond r = 32 mm, since a layer over the whole plate loses the 15 % under the outlet at once), cells, time steps, end time (0.2 s, averaged over 0.1-0.2 s; the study's 1 s would take hours here), solids model (MP-PIC, parcels of 10)
    basis: assumed

gas_inlets:
  - name: slots
    location: {at: wall, z: 7.5 mm, azimuth: 0 deg, count: 8, width: 1 mm, height: 15 mm, angle_to_tangent: 10 deg}
    normal_flow: 40 Nm3/h
    temperature: 293 K

outlets:
  - name: exhaust
    pressure: 106 kPa

initial_bed:
  mass: 10.7 g                          # 60513 spheres
  solids_fraction: 0.5
  outside_radius: 32 mm                 # a ring at the wall, clear of the 15 mm outlet

# Solids model: MP-PIC, 10 spheres a parcel (6051 parcels). DEM with the study's Hertz
# contacts (Y 5 MPa) would resolve a 66 us collision (Hertz estimate at 1 m/s) in 20 steps: 3e5 steps and 2e10
# particle-steps per simulated second, days on two cores; MP-PIC steps at the gas's CFL of
# the 95 m/s jets (8.5 us on 1.5 mm cells). The DEM section stays for a reference run
# (--set physics.solids_model=dem --set numerics.parcel_weight=1).
physics:
  solids_model: mppic
  dem: {contact: hertz, youngs_modulus: 5 MPa, poisson_ratio: 0.45, e: 0.97, mu: 1.0, e_wall: 0.3, mu_wall: 0.6}

numerics:
  parcel_weight: 10
  # the swirl needs the momentum's convection in flux form (README "Vortex unit")
  momentum_convection: conservative
  end_time: 0.2 s
  averaging_start: 0.1 s
