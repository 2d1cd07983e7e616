# Physics-validation variant (added 2026-12-18, round 10: predictions in docs/physics_prereg/2026-12-18-round10.md before its first run): UR5e at 1200 N/m with its base on the part's +y side
name: ur5e_1200_yaw_m90
model: robosuite:UR5e
stiffness_n_per_m: 1200
repeatability_mm: 0.1
base:
  pos_m: [0.0, 0.6, 0.0]
  rpy_deg: [0, 0, -90]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: "UR5e at 1200 N/m with its base on the part's +y side"
