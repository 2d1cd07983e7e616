# Physics-validation variant (added 2026-12-18, round 6: predictions in docs/physics_prereg/2026-12-18-round6.md before its first run): Sawyer at 2500 N/m
name: sawyer_2500
model: robosuite:Sawyer
stiffness_n_per_m: 2500
repeatability_mm: 0.1
base:
  pos_m: [0.6, 0.0, 0.0]
  rpy_deg: [0, 0, 180]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: Rethink Sawyer at 2500 N/m
