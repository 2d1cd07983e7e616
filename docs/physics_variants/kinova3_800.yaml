# Physics-validation variant (added 2026-12-17, round 4: predictions in docs/physics_prereg/2026-12-17-round4.md before its first run): Kinova Gen3 at 800 N/m
name: kinova3_800
model: robosuite:Kinova3
stiffness_n_per_m: 800
repeatability_mm: 0.1
base:
  pos_m: [0.6, 0.0, 0.0]
  rpy_deg: [0, 0, 180]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: Kinova Gen3 at 800 N/m
