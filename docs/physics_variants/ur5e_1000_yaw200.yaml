# Physics-validation variant (added 2026-12-18, round 13: predictions in docs/physics_prereg/2026-12-18-round13.md before its first run): UR5e at 1000 N/m on the +x side, 20° toward +y
name: ur5e_1000_yaw200
model: robosuite:UR5e
stiffness_n_per_m: 1000
repeatability_mm: 0.03
base:
  pos_m: [0.563816, 0.205212, 0.0]
  rpy_deg: [0, 0, -160]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: "UR5e at 1000 N/m on the +x side, 20° toward +y"
