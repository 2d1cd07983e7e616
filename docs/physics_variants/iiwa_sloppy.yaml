# Physics-validation variant: iiwa with a worn 0.6 mm repeatability
name: iiwa_sloppy
model: robosuite:IIWA
stiffness_n_per_m: 2500
repeatability_mm: 0.6
base:
  pos_m: [0.0, 0.6, 0.0]
  rpy_deg: [0, 0, -90]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: iiwa with a worn 0.6 mm repeatability
