# Physics-validation variant (added 2026-12-17, predictions recorded in docs/physics.md §5 before its first run): UR5e at 600 N/m
name: ur5e_600
model: robosuite:UR5e
stiffness_n_per_m: 600
repeatability_mm: 0.1
base:
  pos_m: [0.6, 0.0, 0.0]
  rpy_deg: [0, 0, 180]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: UR5e at 600 N/m
