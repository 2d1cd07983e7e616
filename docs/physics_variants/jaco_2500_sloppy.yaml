# Physics-validation variant (added 2026-12-17, round 4: predictions in docs/physics_prereg/2026-12-17-round4.md before its first run): Jaco at 2500 N/m, +-0.5 mm
name: jaco_2500_sloppy
model: robosuite:Jaco
stiffness_n_per_m: 2500
repeatability_mm: 0.5
base:
  pos_m: [0.6, 0.0, 0.0]
  rpy_deg: [0, 0, 180]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: Jaco at 2500 N/m, +-0.5 mm
