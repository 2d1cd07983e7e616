# Physics-validation variant: Panda with a 0.02 mm repeatability
name: panda_precise
model: robosuite:Panda
stiffness_n_per_m: 1500
repeatability_mm: 0.02
base:
  pos_m: [0.0, -0.6, 0.0]
  rpy_deg: [0, 0, 90]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: Panda with a 0.02 mm repeatability
