# Physics-validation variant (added 2026-12-18, round 11: predictions in docs/physics_prereg/2026-12-18-round11.md before its first run): Sawyer at 1600 N/m, 60 degrees round the part from the -y side toward +x
name: sawyer_1600_yaw120
model: robosuite:Sawyer
stiffness_n_per_m: 1600
repeatability_mm: 0.1
base:
  pos_m: [0.3, -0.519615, 0.0]
  rpy_deg: [0, 0, 120]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: "Sawyer at 1600 N/m, 60 degrees round the part from the -y side toward +x"
