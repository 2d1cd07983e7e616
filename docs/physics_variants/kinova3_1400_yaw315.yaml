# Physics-validation variant (added 2026-12-18, round 11: predictions in docs/physics_prereg/2026-12-18-round11.md before its first run): Kinova3 at 1400 N/m on the -x +y diagonal
name: kinova3_1400_yaw315
model: robosuite:Kinova3
stiffness_n_per_m: 1400
repeatability_mm: 0.1
base:
  pos_m: [-0.424264, 0.424264, 0.0]
  rpy_deg: [0, 0, 315]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: "Kinova3 at 1400 N/m on the -x +y diagonal"
