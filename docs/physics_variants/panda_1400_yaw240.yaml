# Physics-validation variant (added 2026-12-18, round 12: predictions in docs/physics_prereg/2026-12-18-round12.md before its first run): Panda at 1400 N/m on the +x +y side, 60° round from +x
name: panda_1400_yaw240
model: robosuite:Panda
stiffness_n_per_m: 1400
repeatability_mm: 0.1
base:
  pos_m: [0.300000, 0.519615, 0.0]
  rpy_deg: [0, 0, -120]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: "Panda at 1400 N/m on the +x +y side, 60° round from +x"
