# Physics-validation variant (added 2026-12-18, round 6: predictions in docs/physics_prereg/2026-12-18-round6.md before its first run): the paper's iiwa from the Panda's side
name: iiwa_yaw90
model: robosuite:IIWA
stiffness_n_per_m: 2500
repeatability_mm: 0.15
base:
  pos_m: [0.0, -0.6, 0.0]
  rpy_deg: [0, 0, 90]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: "KUKA iiwa (paper values) with its base where the shipped Panda's is (180 degrees round from iiwa)"
