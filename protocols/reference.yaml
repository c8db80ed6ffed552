# The chapter's protocol (sections 2.1 and 2.2): glass beads sieved into the 2 mm capillary,
# compressed to 0.5 kPa and scanned; then sheared in 0.5 deg steps to 9.5 deg and in 5 deg
# steps to 39.5 deg at 0.1 deg/s, with a tomogram after every step: 26 tomograms in all.
name: reference
description: stepwise torsion of glass beads at 0.5 kPa with a tomogram after every step
seed: 20161

sample:
  material: glass_beads          # BSGMS, E = 14.8 GPa, 2500 kg/m^3 (DESIGN.md section 3)
  size: {x10: 20 um, x50: 30 um, x90: 40 um}
  cell_diameter: 2 mm
  fill_height: 2.1 mm
  preparation: sieving

scan:                            # MicroXCT-400, 10x lens, 2x binning
  projections: 2000
  arc: 360 deg
  binning: 2
  voxel: 2.2 um
  exposure: 5 s
  photons: 20000

steps:
  - set_load: {mode: stress, target: 0.5 kPa, rate: 0.05 kPa/s, tolerance: 0.02 kPa, settle: 60 s}
  - scan
  - checkpoint
  - torsion_series:
      velocity: 0.1 deg/s
      segments:
        - {step: 0.5 deg, to: 9.5 deg}
        - {step: 5 deg, to: 39.5 deg}
      after_each:
        - scan
        - checkpoint
