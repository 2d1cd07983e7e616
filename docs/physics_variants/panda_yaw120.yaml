# Physics-validation variant (added 2026-12-18, round 6: predictions in docs/physics_prereg/2026-12-18-round6.md before its first run): Panda (paper values) 30 degrees round the part from the shipped Panda
name: panda_yaw120
model: robosuite:Panda
stiffness_n_per_m: 1500
repeatability_mm: 0.1
base:
  pos_m: [0.3, -0.519615, 0.0]
  rpy_deg: [0, 0, 120]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: "Panda (paper values) with base yaw 120 degrees: 30 degrees round the part from the shipped Panda, half way to panda_yaw150"
