# Physics-validation variant (added 2026-12-18, round 7: predictions in docs/physics_prereg/2026-12-18-round7.md before its first run): Panda (paper values) with its base where the shipped UR5e's is (90 degrees round from panda)
name: panda_yaw180
model: robosuite:Panda
stiffness_n_per_m: 1500
repeatability_mm: 0.1
base:
  pos_m: [0.6, 0.0, 0.0]
  rpy_deg: [0, 0, 180]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: "Panda (paper values) with its base where the shipped UR5e's is (90 degrees round from panda)"
