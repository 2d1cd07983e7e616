# Physics-validation variant (added 2026-12-18, round 13: predictions in docs/physics_prereg/2026-12-18-round13.md before its first run): UR5e at 500 N/m on the -x side, 30° toward -y
name: ur5e_500_yaw30
model: robosuite:UR5e
stiffness_n_per_m: 500
repeatability_mm: 0.03
base:
  pos_m: [-0.519615, -0.300000, 0.0]
  rpy_deg: [0, 0, 30]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: "UR5e at 500 N/m on the -x side, 30° toward -y"
