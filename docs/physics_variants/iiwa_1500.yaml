# Physics-validation variant (added 2026-12-17, predictions recorded in docs/physics.md §5 before its first run): iiwa at 1500 N/m
name: iiwa_1500
model: robosuite:IIWA
stiffness_n_per_m: 1500
repeatability_mm: 0.15
base:
  pos_m: [0.0, 0.6, 0.0]
  rpy_deg: [0, 0, -90]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: iiwa at 1500 N/m
