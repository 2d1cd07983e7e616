# Physics-validation variant: iiwa at 1000 N/m
name: iiwa_soft
model: robosuite:IIWA
stiffness_n_per_m: 1000
repeatability_mm: 0.15
base:
  pos_m: [0.0, 0.6, 0.0]
  rpy_deg: [0, 0, -90]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: iiwa at 1000 N/m
