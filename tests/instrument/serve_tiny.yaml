# The served session of the PyVISA test (tests/instrument/serve_pyvisa_test.py), on the tiny
# preset. vmst serve takes the sample, seed and scan from here; the steps size the run (the
# contact stiffness from the highest load, the time compression from the fastest rotation at
# the lowest load): the client's session uses the same load and velocity, so its replay
# protocol sizes the run the same way.
name: serve_tiny
description: a load, a 1 deg shear and a scan of a few hundred beads, driven over SCPI
seed: 5
sample:
  material: glass_beads
  size: {uniform: [27 um, 32 um]}
  cell_diameter: 2 mm
  fill_height: 2.1 mm
scan: {projections: 400, binning: 2, voxel: 4 um, exposure: 1 s}
steps:
  - set_load: {mode: stress, target: 0.5 kPa, rate: 0.5 kPa/s, tolerance: 0.05 kPa, settle: 4 s}
  - shear: {by: 1 deg, velocity: 0.5 deg/s}
  - scan
