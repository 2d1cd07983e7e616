# Physics-validation variant (added 2026-12-18, round 11: predictions in docs/physics_prereg/2026-12-18-round11.md before its first run): UR5e at 900 N/m on the +x -y diagonal
name: ur5e_900_yaw135
model: robosuite:UR5e
stiffness_n_per_m: 900
repeatability_mm: 0.1
base:
  pos_m: [0.424264, -0.424264, 0.0]
  rpy_deg: [0, 0, 135]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: "UR5e at 900 N/m on the +x -y diagonal"
