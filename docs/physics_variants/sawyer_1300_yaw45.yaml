# Physics-validation variant (added 2026-12-18, round 10: predictions in docs/physics_prereg/2026-12-18-round10.md before its first run): Sawyer at 1300 N/m with its base on the part's -x -y diagonal
name: sawyer_1300_yaw45
model: robosuite:Sawyer
stiffness_n_per_m: 1300
repeatability_mm: 0.1
base:
  pos_m: [-0.424264, -0.424264, 0.0]
  rpy_deg: [0, 0, 45]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: "Sawyer at 1300 N/m with its base on the part's -x -y diagonal"
