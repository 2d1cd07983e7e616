# Physics-validation variant (added 2026-12-18, round 11: predictions in docs/physics_prereg/2026-12-18-round11.md before its first run): Panda at 800 N/m, 0.3 mm repeatability, 120 degrees round the part from the shipped Panda (+x +y side)
name: panda_800_yaw210_sloppy
model: robosuite:Panda
stiffness_n_per_m: 800
repeatability_mm: 0.3
base:
  pos_m: [0.519615, 0.3, 0.0]
  rpy_deg: [0, 0, 210]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: "Panda at 800 N/m, 0.3 mm repeatability, 120 degrees round the part from the shipped Panda (+x +y side)"
