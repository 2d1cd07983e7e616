# Physics-validation variant (added 2026-12-18, round 10: predictions in docs/physics_prereg/2026-12-18-round10.md before its first run): iiwa at 1000 N/m with its base on the part's -x +y diagonal
name: iiwa_1000_yaw_m45
model: robosuite:IIWA
stiffness_n_per_m: 1000
repeatability_mm: 0.15
base:
  pos_m: [-0.424264, 0.424264, 0.0]
  rpy_deg: [0, 0, -45]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: "iiwa at 1000 N/m with its base on the part's -x +y diagonal"
