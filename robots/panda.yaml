# Franka Emika Panda; the paper's values (§IV-C): 1500 N/m, ±0.1 mm.
name: panda
model: robosuite:Panda
stiffness_n_per_m: 1500
repeatability_mm: 0.1
base:
  pos_m: [0.0, -0.6, 0.0]
  rpy_deg: [0, 0, 90]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: Franka Emika Panda
