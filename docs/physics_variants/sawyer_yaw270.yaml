# Physics-validation variant (added 2026-12-18, round 7: predictions in docs/physics_prereg/2026-12-18-round7.md before its first run): Rethink Sawyer at 1500 N/m with its base on the part's +y side (where the shipped iiwa's is)
name: sawyer_yaw270
model: robosuite:Sawyer
stiffness_n_per_m: 1500
repeatability_mm: 0.1
base:
  pos_m: [0.0, 0.6, 0.0]
  rpy_deg: [0, 0, -90]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: "Rethink Sawyer at 1500 N/m with its base on the part's +y side (where the shipped iiwa's is)"
