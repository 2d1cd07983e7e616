# Physics-validation variant (added 2026-12-18, round 6: predictions in docs/physics_prereg/2026-12-18-round6.md before its first run): Sawyer (1500 N/m) from the other side of the part
name: sawyer_yaw0
model: robosuite:Sawyer
stiffness_n_per_m: 1500
repeatability_mm: 0.1
base:
  pos_m: [-0.6, 0.0, 0.0]
  rpy_deg: [0, 0, 0]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: "Rethink Sawyer at 1500 N/m, base on the part's -x side (180 degrees round from sawyer)"
