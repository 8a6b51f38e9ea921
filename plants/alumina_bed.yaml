# Alumina bed (Geldart B, CFD-DEM with parcels) for the fluidization curve and u_mf.
# The packed bed of this angular powder has voidage 0.63 (solids fraction 0.37): close pack
# is set there, or the bed compacts and Ergun's pressure drop changes by a factor 2.
# Sweep the velocity: --set gas_inlets.air_grid.superficial_velocity="0.02 m/s".
name: alumina_bed
kind: bubbling_bed
extends: bubbling_bed
description: Alumina bed, 0.14 m column, 84 um angular Geldart B powder, parcels of 2.16 mm; fluidization curve 0-0.125 m/s
sources:
  - ref: physics.md 6d
    covers: column 0.14 m diameter, bed 0.1 m at voidage 0.63, alumina 3387 kg/m^3, mean 84.06 um, sphericity 0.679, air at room conditions, velocities 0 to 0.125 m/s, parcels of 2.16 mm (1e5) or 1.48 mm (3e5), e 0.9, friction 0.3
    basis: literature
  - ref: assumed here
    covers: size distribution (lognormal around the mean, gsd 1.3, as no sieve table is at hand), column height 0.5 m, cell size 7 mm, spring stiffness 5000 N/m, base velocity 0.06 m/s, initial solids fraction 0.365 (just below close pack 0.37; the mass is that of the study's bed)
    basis: assumed
  - ref: physics.md 6d (Ergun with sphericity)
    covers: expected u_mf about 0.027 m/s at voidage 0.63 (0.015 at 0.55; Wen-Yu about 0.008)
    basis: literature

vessel:
  sections:
    - {name: column, shape: cylinder, diameter: 0.14 m, height: 0.5 m}

gas_inlets:
  - name: air_grid
    superficial_velocity: 0.06 m/s      # about 2 u_mf (Ergun with sphericity at voidage 0.63)
    temperature: 20 degC

materials:
  - {name: glass_beads, remove: true}   # the template's beads
  - name: alumina
    density: 3387 kg/m^3
    size: {lognormal: {d50: 84.06 um, gsd: 1.3, bins: 7}}
    sphericity: 0.679
    heat_capacity: 880 J/(kg*K)
    restitution: 0.9
    friction: 0.3

initial_bed:
  material: alumina
  mass: 1.93 kg                         # 3387 x 0.37 x pi 0.07^2 x 0.1 m
  solids_fraction: 0.365
  temperature: 20 degC
  placement: random

physics:
  solids_model: dem
  drag: gidaspow                        # Ergun (with sphericity) in the packed and dense bed
  dem: {contact: linear, k_n: 5000 N/m, e: 0.9, mu: 0.3}
  mppic: {eps_cp: 0.37}

numerics:
  cell_size: 7 mm
  parcel_diameter: 2.16 mm              # about 1e5 parcels; 1.48 mm gives 3e5
  end_time: 10 s
  averaging_start: 5 s
  dt_initial: 1.0e-5 s
  dt_min: 1.0e-8 s
  dt_max: 1.0e-4 s
