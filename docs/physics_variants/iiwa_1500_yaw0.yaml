# Physics-validation variant (added 2026-12-18, round 7: predictions in docs/physics_prereg/2026-12-18-round7.md before its first run): KUKA iiwa at 1500 N/m with its base on the part's -x side
name: iiwa_1500_yaw0
model: robosuite:IIWA
stiffness_n_per_m: 1500
repeatability_mm: 0.15
base:
  pos_m: [-0.6, 0.0, 0.0]
  rpy_deg: [0, 0, 0]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: "KUKA iiwa at 1500 N/m with its base on the part's -x side"
