# Physics-validation variant (added 2026-12-17, round 5: predictions in docs/physics_prereg/2026-12-17-round5.md before its first run): Jaco at 600 N/m
name: jaco_600
model: robosuite:Jaco
stiffness_n_per_m: 600
repeatability_mm: 0.15
base:
  pos_m: [0.6, 0.0, 0.0]
  rpy_deg: [0, 0, 180]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: Jaco at 600 N/m
