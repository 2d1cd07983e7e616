# Physics-validation variant (added 2026-12-17, predictions recorded in docs/physics.md §5 before its first run): Panda at 2000 N/m, ±0.3 mm
name: panda_2000_sloppy
model: robosuite:Panda
stiffness_n_per_m: 2000
repeatability_mm: 0.3
base:
  pos_m: [0.0, -0.6, 0.0]
  rpy_deg: [0, 0, 90]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: Panda at 2000 N/m, ±0.3 mm
