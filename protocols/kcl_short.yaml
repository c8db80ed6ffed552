# KCl (potassium chloride) on the elastoplastic contact law with caking (model 3): load, a rest
# of one caking time so that the contacts cement, then the short protocol's steps.
name: kcl_short
description: KCl at 1 kPa, caked for 15 min, three 0.5 deg and two 5 deg steps
seed: 13

sample:
  material: kcl                  # density 1980 kg/m^3, contact stiffness 9.8 kN/m, t_c 15 min
  size: {x10: 3 um, x50: 20 um, x90: 50 um}
  cell_diameter: 2 mm
  fill_height: 2.1 mm
  preparation: sieving

scan:
  projections: 2000
  binning: 2
  voxel: 2.2 um
  exposure: 5 s

steps:
  - set_load: {mode: stress, target: 1 kPa, rate: 0.05 kPa/s, tolerance: 0.05 kPa, settle: 60 s}
  - hold: {duration: 15 min}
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
