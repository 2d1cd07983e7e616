# Physics-validation variant: UR5e with a worn 0.5 mm repeatability
name: ur5e_sloppy
model: robosuite:UR5e
stiffness_n_per_m: 2000
repeatability_mm: 0.5
base:
  pos_m: [0.6, 0.0, 0.0]
  rpy_deg: [0, 0, 180]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: UR5e with a worn 0.5 mm repeatability
