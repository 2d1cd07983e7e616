# Physics-validation variant (added 2026-12-17, round 4: predictions in docs/physics_prereg/2026-12-17-round4.md before its first run): Rethink Sawyer at 900 N/m
name: sawyer_900
model: robosuite:Sawyer
stiffness_n_per_m: 900
repeatability_mm: 0.1
base:
  pos_m: [0.6, 0.0, 0.0]
  rpy_deg: [0, 0, 180]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: Rethink Sawyer at 900 N/m
