# Physics-validation variant (added 2026-12-18, round 12: predictions in docs/physics_prereg/2026-12-18-round12.md before its first run): UR5e at 2500 N/m, repeatability 0.3 mm, where the iiwa stands (+y)
name: ur5e_2500_yaw270_sloppy
model: robosuite:UR5e
stiffness_n_per_m: 2500
repeatability_mm: 0.3
base:
  pos_m: [0.000000, 0.600000, 0.0]
  rpy_deg: [0, 0, -90]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: "UR5e at 2500 N/m, repeatability 0.3 mm, where the iiwa stands (+y)"
