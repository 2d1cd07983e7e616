# Physics-validation variant (added 2026-12-17, round 5: predictions in docs/physics_prereg/2026-12-17-round5.md before its first run): iiwa (paper values) with its base 60 degrees back round the part
name: iiwa_yaw_m60
model: robosuite:IIWA
stiffness_n_per_m: 2500
repeatability_mm: 0.15
base:
  pos_m: [0.519615, 0.3, 0.0]
  rpy_deg: [0, 0, -150]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: iiwa (paper values) with its base 60 degrees back round the part
