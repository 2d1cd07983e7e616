# The paper's "UR5" (2000 N/m, ±0.1 mm), as robosuite's UR5e model.
name: ur5e
model: robosuite:UR5e
stiffness_n_per_m: 2000
repeatability_mm: 0.1
base:
  pos_m: [0.6, 0.0, 0.0]
  rpy_deg: [0, 0, 180]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: Universal Robots UR5e
