# Physics-validation variant (added 2026-12-17, round 4: predictions in docs/physics_prereg/2026-12-17-round4.md before its first run): UR5e at 3000 N/m, +-0.03 mm
name: ur5e_3000_precise
model: robosuite:UR5e
stiffness_n_per_m: 3000
repeatability_mm: 0.03
base:
  pos_m: [0.6, 0.0, 0.0]
  rpy_deg: [0, 0, 180]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: UR5e at 3000 N/m, +-0.03 mm
