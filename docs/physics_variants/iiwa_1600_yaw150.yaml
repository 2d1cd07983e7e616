# Physics-validation variant (added 2026-12-18, round 13: predictions in docs/physics_prereg/2026-12-18-round13.md before its first run): iiwa at 1600 N/m on the +x side, 30° toward -y
name: iiwa_1600_yaw150
model: robosuite:IIWA
stiffness_n_per_m: 1600
repeatability_mm: 0.15
base:
  pos_m: [0.519615, -0.300000, 0.0]
  rpy_deg: [0, 0, 150]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: "iiwa at 1600 N/m on the +x side, 30° toward -y"
