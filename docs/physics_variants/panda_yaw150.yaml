# Physics-validation variant (added 2026-12-17, round 5: predictions in docs/physics_prereg/2026-12-17-round5.md before its first run): Panda (paper values) with base yaw 150 degrees: 60 degrees round the part from the shipped Panda
name: panda_yaw150
model: robosuite:Panda
stiffness_n_per_m: 1500
repeatability_mm: 0.1
base:
  pos_m: [0.519615, -0.3, 0.0]
  rpy_deg: [0, 0, 150]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: "Panda (paper values) with base yaw 150 degrees: 60 degrees round the part from the shipped Panda"
