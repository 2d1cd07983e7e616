# Physics-validation variant (added 2026-12-18, round 7: predictions in docs/physics_prereg/2026-12-18-round7.md before its first run): Kinova Gen3 at 1000 N/m with its base on the part's -x side
name: kinova3_1000_yaw0
model: robosuite:Kinova3
stiffness_n_per_m: 1000
repeatability_mm: 0.1
base:
  pos_m: [-0.6, 0.0, 0.0]
  rpy_deg: [0, 0, 0]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: "Kinova Gen3 at 1000 N/m with its base on the part's -x side"
