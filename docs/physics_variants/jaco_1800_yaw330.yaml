# Physics-validation variant (added 2026-12-18, round 12: predictions in docs/physics_prereg/2026-12-18-round12.md before its first run): Jaco at 1800 N/m on the -x side, 30° toward +y
name: jaco_1800_yaw330
model: robosuite:Jaco
stiffness_n_per_m: 1800
repeatability_mm: 0.15
base:
  pos_m: [-0.519615, 0.300000, 0.0]
  rpy_deg: [0, 0, -30]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: "Jaco at 1800 N/m on the -x side, 30° toward +y"
