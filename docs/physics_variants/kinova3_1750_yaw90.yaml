# Physics-validation variant (added 2026-12-18, round 9: predictions in docs/physics_prereg/2026-12-18-round9.md before its first run): Kinova Gen3 at 1750 N/m with its base on the part's -y side
name: kinova3_1750_yaw90
model: robosuite:Kinova3
stiffness_n_per_m: 1750
repeatability_mm: 0.1
base:
  pos_m: [0.0, -0.6, 0.0]
  rpy_deg: [0, 0, 90]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: "Kinova Gen3 at 1750 N/m with its base on the part's -y side"
