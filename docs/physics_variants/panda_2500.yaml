# Physics-validation variant (added 2026-12-17, round 3: predictions in docs/physics_prereg/2026-12-17-round3.md before its first run): Panda at 2500 N/m
name: panda_2500
model: robosuite:Panda
stiffness_n_per_m: 2500
repeatability_mm: 0.1
base:
  pos_m: [0.0, -0.6, 0.0]
  rpy_deg: [0, 0, 90]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: Panda at 2500 N/m
