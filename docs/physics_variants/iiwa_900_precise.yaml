# Physics-validation variant (added 2026-12-17, round 3: predictions in docs/physics_prereg/2026-12-17-round3.md before its first run): iiwa at 900 N/m, ±0.05 mm
name: iiwa_900_precise
model: robosuite:IIWA
stiffness_n_per_m: 900
repeatability_mm: 0.05
base:
  pos_m: [0.0, 0.6, 0.0]
  rpy_deg: [0, 0, -90]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: iiwa at 900 N/m, ±0.05 mm
