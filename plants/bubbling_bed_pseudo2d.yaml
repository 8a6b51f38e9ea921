# Pseudo-2-D bubbling bed of the MFiX-DEM drag comparison (Mueller et al. 2008 experiments):
# 9240 poppy seeds of 1.2 mm in a 44 x 10 mm column, air at 0.9 m/s (base; 0.5 to 1.2 m/s
# studied, u_mf about 0.3 m/s). Real particles: one particle per parcel, soft-sphere DEM.
name: bubbling_bed_pseudo2d
kind: bubbling_bed
extends: bubbling_bed
description: Pseudo-2-D bubbling bed (Mueller et al. 2008), 9240 x 1.2 mm seeds, 44 x 10 x 133.2 mm, DEM, 0.9 m/s
sources:
  - ref: physics.md 6c (MFiX-DEM drag comparison; Mueller et al. 2008 experiments)
    covers: box 44 x 10 x 133.2 mm, the comparison heights 15, 25 and 35 mm, 9240 spheres 1.2 mm 1000 kg/m^3 stacked to 39.6 mm, U 0.9 m/s, uniform bottom inlet, outlet 101.32 kPa, air 1.2 kg/m^3 and 1.8e-5 Pa s, contact (Y 1.2e8 Pa, Poisson 0.3, e 0.986, mu 0.1), grid 12 x 24 x 3, 30 s averaged over the last 20 s
    basis: measured
  - ref: derived here
    covers: initial_bed.solids_fraction 0.48 (9240 spheres in 44 x 10 x 39.6 mm); drag law bvk as the base (closest to DNS in the comparison); time steps
    basis: assumed

vessel:
  sections:
    - {name: column, shape: box, width: 44 mm, depth: 10 mm, height: 133.2 mm}

gas:
  temperature: 293.15 K
  viscosity: 1.8e-5 Pa*s                # as in the study (air at 101.32 kPa, 293 K is 1.2 kg/m^3)

gas_inlets:
  - name: air_grid
    superficial_velocity: 0.9 m/s       # base case; the study runs 0.5 to 1.2 m/s
    temperature: 293.15 K

outlets:
  - name: top
    pressure: 101.32 kPa

materials:
  - {name: glass_beads, remove: true}   # the template's beads
  - name: poppy_seeds
    density: 1000 kg/m^3
    size: {mono: 1.2 mm}
    youngs_modulus: 1.2e8 Pa
    poisson_ratio: 0.3
    restitution: 0.986
    friction: 0.1

initial_bed:
  material: poppy_seeds
  height: 39.6 mm                       # regularly stacked in the experiment
  solids_fraction: 0.48                 # 9240 spheres
  temperature: 293.15 K
  placement: lattice

physics:
  solids_model: dem
  drag: bvk
  dem: {contact: hertz, youngs_modulus: 1.2e8 Pa, poisson_ratio: 0.3, e: 0.986, mu: 0.1, e_wall: 0.986, mu_wall: 0.1}

monitors:
  # the study's comparison heights: time-averaged axial particle velocity and granular
  # temperature across the bed (summary.json cross_sections, lateral_profile)
  cross_sections: [15 mm, 25 mm, 35 mm]

numerics:
  cells: [12, 3, 24]                    # the study's grid (x, depth, height): 3.67 x 3.33 x 5.55 mm
  parcel_weight: 1                      # real particles
  end_time: 30 s
  averaging_start: 10 s                 # average over the last 20 s
  dt_initial: 1.0e-5 s
  dt_min: 1.0e-8 s
  dt_max: 1.0e-4 s
  output_interval: 0.01 s
  checkpoint_interval: 5 s
