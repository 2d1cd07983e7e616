# Physics-validation variant (added 2026-12-18, round 12: predictions in docs/physics_prereg/2026-12-18-round12.md before its first run): iiwa at 1800 N/m on the -x +y side, 120° round from +x
name: iiwa_1800_yaw300
model: robosuite:IIWA
stiffness_n_per_m: 1800
repeatability_mm: 0.15
base:
  pos_m: [-0.300000, 0.519615, 0.0]
  rpy_deg: [0, 0, -60]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: "iiwa at 1800 N/m on the -x +y side, 120° round from +x"
