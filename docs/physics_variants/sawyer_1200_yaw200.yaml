# Physics-validation variant (added 2026-12-18, round 12: predictions in docs/physics_prereg/2026-12-18-round12.md before its first run): Sawyer at 1200 N/m on the +x side, 20° toward +y
name: sawyer_1200_yaw200
model: robosuite:Sawyer
stiffness_n_per_m: 1200
repeatability_mm: 0.1
base:
  pos_m: [0.563816, 0.205212, 0.0]
  rpy_deg: [0, 0, -160]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: "Sawyer at 1200 N/m on the +x side, 20° toward +y"
