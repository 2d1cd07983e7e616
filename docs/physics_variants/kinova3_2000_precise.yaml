# Physics-validation variant (added 2026-12-17, round 5: predictions in docs/physics_prereg/2026-12-17-round5.md before its first run): Kinova Gen3 at 2000 N/m, +-0.05 mm
name: kinova3_2000_precise
model: robosuite:Kinova3
stiffness_n_per_m: 2000
repeatability_mm: 0.05
base:
  pos_m: [0.6, 0.0, 0.0]
  rpy_deg: [0, 0, 180]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: Kinova Gen3 at 2000 N/m, +-0.05 mm
