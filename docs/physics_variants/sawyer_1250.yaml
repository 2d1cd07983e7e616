# Physics-validation variant (added 2026-12-17, round 5: predictions in docs/physics_prereg/2026-12-17-round5.md before its first run): Rethink Sawyer at 1250 N/m
name: sawyer_1250
model: robosuite:Sawyer
stiffness_n_per_m: 1250
repeatability_mm: 0.1
base:
  pos_m: [0.6, 0.0, 0.0]
  rpy_deg: [0, 0, 180]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: Rethink Sawyer at 1250 N/m
