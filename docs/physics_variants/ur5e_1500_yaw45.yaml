# Physics-validation variant (added 2026-12-18, round 8: predictions in docs/physics_prereg/2026-12-18-round8.md before its first run): UR5e at 1500 N/m with its base on the part's -x -y diagonal
name: ur5e_1500_yaw45
model: robosuite:UR5e
stiffness_n_per_m: 1500
repeatability_mm: 0.1
base:
  pos_m: [-0.424264, -0.424264, 0.0]
  rpy_deg: [0, 0, 45]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: "UR5e at 1500 N/m with its base on the part's -x -y diagonal"
