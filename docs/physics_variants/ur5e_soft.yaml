# Physics-validation variant: UR5e at 1000 N/m
name: ur5e_soft
model: robosuite:UR5e
stiffness_n_per_m: 1000
repeatability_mm: 0.1
base:
  pos_m: [0.6, 0.0, 0.0]
  rpy_deg: [0, 0, 180]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: UR5e at 1000 N/m
