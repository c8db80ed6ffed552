# The discrepancy workflow's test and demonstration protocol: a bed of ~300 beads on the tiny
# preset, loaded, scanned, then two 1 deg shear moves with a tomogram after each (3 tomograms).
name: diagnose_tiny
description: load, scan, two 1 deg moves each followed by a scan; for vmst diagnose
seed: 21
sample:
  material: glass_beads
  size: {uniform: [27 um, 32 um]}
  cell_diameter: 2 mm
  fill_height: 2.1 mm
  preparation: sieving
scan: {projections: 2000, binning: 2, voxel: 4.4 um, exposure: 1 s}
steps:
  - set_load: {mode: stress, target: 0.5 kPa, rate: 5 kPa/s, tolerance: 0.05 kPa, settle: 2 s}
  - scan
  - shear: {by: 1 deg, velocity: 0.1 deg/s}
  - scan
  - shear: {by: 1 deg, velocity: 0.1 deg/s}
  - scan
