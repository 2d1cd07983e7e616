# Physics-validation variant (added 2026-12-18, round 10: predictions in docs/physics_prereg/2026-12-18-round10.md before its first run): Kinova Gen3 at 1200 N/m with its base on the part's +x -y diagonal
name: kinova3_1200_yaw135
model: robosuite:Kinova3
stiffness_n_per_m: 1200
repeatability_mm: 0.1
base:
  pos_m: [0.424264, -0.424264, 0.0]
  rpy_deg: [0, 0, 135]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: "Kinova Gen3 at 1200 N/m with its base on the part's +x -y diagonal"
