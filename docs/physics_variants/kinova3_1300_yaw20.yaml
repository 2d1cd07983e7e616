# Physics-validation variant (added 2026-12-18, round 13: predictions in docs/physics_prereg/2026-12-18-round13.md before its first run): Kinova3 at 1300 N/m on the -x side, 20° toward -y
name: kinova3_1300_yaw20
model: robosuite:Kinova3
stiffness_n_per_m: 1300
repeatability_mm: 0.1
base:
  pos_m: [-0.563816, -0.205212, 0.0]
  rpy_deg: [0, 0, 20]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: "Kinova3 at 1300 N/m on the -x side, 20° toward -y"
