# Physics-validation variant (added 2026-12-18, round 10: predictions in docs/physics_prereg/2026-12-18-round10.md before its first run): Panda at 1000 N/m with its base 30 degrees round the part from the shipped Panda
name: panda_1000_yaw60
model: robosuite:Panda
stiffness_n_per_m: 1000
repeatability_mm: 0.1
base:
  pos_m: [-0.3, -0.519615, 0.0]
  rpy_deg: [0, 0, 60]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: "Panda at 1000 N/m with its base 30 degrees round the part from the shipped Panda"
