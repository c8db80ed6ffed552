# A short protocol for tests and first runs: the reference protocol's steps of both sizes,
# three of 0.5 deg and two of 5 deg, with a tomogram after each: 6 tomograms.
name: short
description: three 0.5 deg steps and two 5 deg steps of glass beads at 0.5 kPa
seed: 7

sample:
  material: glass_beads
  size: {x10: 20 um, x50: 30 um, x90: 40 um}
  cell_diameter: 2 mm
  fill_height: 2.1 mm
  preparation: sieving

scan:
  projections: 2000
  binning: 2
  voxel: 2.2 um
  exposure: 5 s

steps:
  - set_load: {mode: stress, target: 0.5 kPa, rate: 0.05 kPa/s, tolerance: 0.02 kPa, settle: 60 s}
  - scan
  - checkpoint
  - torsion_series:
      velocity: 0.1 deg/s
      segments:
        - {step: 0.5 deg, to: 1.5 deg}
        - {step: 5 deg, to: 11.5 deg}
      after_each:
        - scan
        - checkpoint
