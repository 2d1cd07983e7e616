# Physics-validation variant (added 2026-12-18, round 11: predictions in docs/physics_prereg/2026-12-18-round11.md before its first run): iiwa at 1100 N/m where the UR5e stands (+x)
name: iiwa_1100_yaw180
model: robosuite:IIWA
stiffness_n_per_m: 1100
repeatability_mm: 0.15
base:
  pos_m: [0.6, 0.0, 0.0]
  rpy_deg: [0, 0, 180]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: "iiwa at 1100 N/m where the UR5e stands (+x)"
