# The README's demonstration of vmst diagnose: protocols/diagnose_tiny.yaml with a lower-piston
# drag switched on. `vmst run` of this file plays the measurement; `vmst diagnose` is given only
# that session's tomograms and sensor logs and the plain diagnose_tiny.yaml as its model.
name: diagnose_tiny
description: load, scan, two 1 deg moves each followed by a scan; the lower piston dragged along
seed: 21
sample:
  material: glass_beads
  size: {uniform: [27 um, 32 um]}
  cell_diameter: 2 mm
  fill_height: 2.1 mm
  preparation: sieving
scan: {projections: 2000, binning: 2, voxel: 4.4 um, exposure: 1 s}
effects: {lower_piston_drag: {fraction: 0.25}}
steps:
  - set_load: {mode: stress, target: 0.5 kPa, rate: 5 kPa/s, tolerance: 0.05 kPa, settle: 2 s}
  - scan
  - shear: {by: 1 deg, velocity: 0.1 deg/s}
  - scan
  - shear: {by: 1 deg, velocity: 0.1 deg/s}
  - scan
