# Physics-validation variant (added 2026-12-18, round 9: predictions in docs/physics_prereg/2026-12-18-round9.md before its first run): Jaco at 1500 N/m with its base on the part's +y side
name: jaco_1500_yaw_m90
model: robosuite:Jaco
stiffness_n_per_m: 1500
repeatability_mm: 0.15
base:
  pos_m: [0.0, 0.6, 0.0]
  rpy_deg: [0, 0, -90]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: "Jaco at 1500 N/m with its base on the part's +y side"
