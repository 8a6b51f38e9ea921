# The README's main job: a small 3-D bubbling bed of Geldart B glass beads that runs in a
# few minutes on 2 CPU cores. Copy this file to start a plant of your own.
name: demo
kind: bubbling_bed
extends: bubbling_bed
description: Demo - small 3-D bubbling bed of 0.5 mm glass beads in air, 0.1 x 0.1 x 0.3 m, 2 s
sources:
  - ref: physics.md 2a (MP-PIC parameters); Wen & Yu 1966 for u_mf
    covers: a made-up demonstration case; u_mf of 0.5 mm, 2500 kg/m^3 beads in air is about 0.19 m/s (Wen-Yu)
    basis: representative

vessel:
  sections:
    - {name: column, shape: box, width: 0.1 m, depth: 0.1 m, height: 0.3 m}

gas_inlets:
  - name: air_grid
    superficial_velocity: 0.45 m/s      # about 2.4 u_mf: a freely bubbling bed
    pressure: 102.54 kPa                # expected: outlet + bed weight per area (1.21 kPa)

initial_bed:
  height: 0.09 m                        # 1.24 kg of beads
  solids_fraction: 0.55

numerics:
  cell_size: 1 cm                       # 10 x 10 x 30 cells
  n_parcels: 30000                      # about 250 beads per parcel (a 3.2 mm sphere < 1 cm cell)
  end_time: 2 s
  averaging_start: 1 s
  output_interval: 0.05 s
  checkpoint_interval: 0.5 s

# What the run records beside its time series (README, "Monitors"): probes read a point, a
# layer of cells or a box every sample; flux planes count the solids mass through them each
# way; cross-sections give radial profiles and maps of the time-averaged fields.
monitors:
  probes:
    - {name: bed_centre, kind: point, at: [0 m, 0 m, 0.04 m], quantities: [pressure, solids_fraction]}
    - {name: freeboard, kind: plane, axis: z, position: 0.2 m, quantities: [gas_velocity], interval: 0.02 s}
    - {name: lower_bed, kind: volume, lower: [-0.05 m, -0.05 m, 0 m], upper: [0.05 m, 0.05 m, 0.04 m],
       quantities: [bulk_density]}
  flux_planes:
    - {name: bed_middle, axis: z, position: 0.05 m}
  cross_sections: [0.04 m, 0.2 m]
