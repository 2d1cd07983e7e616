# Physics-validation variant (added 2026-12-17, round 4: predictions in docs/physics_prereg/2026-12-17-round4.md before its first run): iiwa at 1750 N/m with its base 45 degrees further round the part
name: iiwa_1750_yaw45
model: robosuite:IIWA
stiffness_n_per_m: 1750
repeatability_mm: 0.15
base:
  pos_m: [-0.424264, 0.424264, 0.0]
  rpy_deg: [0, 0, -45]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: iiwa at 1750 N/m with its base 45 degrees further round the part
