# Physics-validation variant (added 2026-12-17, round 5: predictions in docs/physics_prereg/2026-12-17-round5.md before its first run): Panda at 1100 N/m, +-0.03 mm
name: panda_1100_precise
model: robosuite:Panda
stiffness_n_per_m: 1100
repeatability_mm: 0.03
base:
  pos_m: [0.0, -0.6, 0.0]
  rpy_deg: [0, 0, 90]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: Panda at 1100 N/m, +-0.03 mm
