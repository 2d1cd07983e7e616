# Physics-validation variant (added 2026-12-17, second round: predictions of the final model recorded in docs/physics_prereg/ before its first run): Panda at 1250 N/m
name: panda_1250
model: robosuite:Panda
stiffness_n_per_m: 1250
repeatability_mm: 0.1
base:
  pos_m: [0.0, -0.6, 0.0]
  rpy_deg: [0, 0, 90]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: Panda at 1250 N/m
