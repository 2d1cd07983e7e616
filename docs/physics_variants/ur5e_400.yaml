# Physics-validation variant (added 2026-12-17, second round: predictions of the final model recorded in docs/physics_prereg/ before its first run): UR5e at 400 N/m
name: ur5e_400
model: robosuite:UR5e
stiffness_n_per_m: 400
repeatability_mm: 0.1
base:
  pos_m: [0.6, 0.0, 0.0]
  rpy_deg: [0, 0, 180]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: UR5e at 400 N/m
