# Physics-validation variant (added 2026-12-18, round 8: predictions in docs/physics_prereg/2026-12-18-round8.md before its first run): Panda at 900 N/m and 0.3 mm with its base 60 degrees round the part from the shipped Panda
name: panda_900_yaw30_sloppy
model: robosuite:Panda
stiffness_n_per_m: 900
repeatability_mm: 0.3
base:
  pos_m: [-0.519615, -0.3, 0.0]
  rpy_deg: [0, 0, 30]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: "Panda at 900 N/m and 0.3 mm with its base 60 degrees round the part from the shipped Panda"
