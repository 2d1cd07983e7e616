# Physics-validation variant: Panda at 600 N/m
name: panda_600
model: robosuite:Panda
stiffness_n_per_m: 600
repeatability_mm: 0.1
base:
  pos_m: [0.0, -0.6, 0.0]
  rpy_deg: [0, 0, 90]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: Panda at 600 N/m
