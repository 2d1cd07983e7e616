# Physics-validation variant (added 2026-12-18, round 9: predictions in docs/physics_prereg/2026-12-18-round9.md before its first run): Panda at 1100 N/m with its base 30 degrees round the part from the shipped Panda, toward +x
name: panda_1100_yaw120
model: robosuite:Panda
stiffness_n_per_m: 1100
repeatability_mm: 0.1
base:
  pos_m: [0.3, -0.519615, 0.0]
  rpy_deg: [0, 0, 120]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: "Panda at 1100 N/m with its base 30 degrees round the part from the shipped Panda, toward +x"
