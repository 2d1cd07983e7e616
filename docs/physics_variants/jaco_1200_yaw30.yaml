# Physics-validation variant (added 2026-12-18, round 11: predictions in docs/physics_prereg/2026-12-18-round11.md before its first run): Jaco at 1200 N/m on the -x side, 30 degrees toward -y
name: jaco_1200_yaw30
model: robosuite:Jaco
stiffness_n_per_m: 1200
repeatability_mm: 0.15
base:
  pos_m: [-0.519615, -0.3, 0.0]
  rpy_deg: [0, 0, 30]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: "Jaco at 1200 N/m on the -x side, 30 degrees toward -y"
