# Physics-validation variant (added 2026-12-18, round 6: predictions in docs/physics_prereg/2026-12-18-round6.md before its first run): Jaco (1000 N/m) from the other side of the part
name: jaco_yaw0
model: robosuite:Jaco
stiffness_n_per_m: 1000
repeatability_mm: 0.15
base:
  pos_m: [-0.6, 0.0, 0.0]
  rpy_deg: [0, 0, 0]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: "Kinova Jaco at 1000 N/m, base on the part's -x side (180 degrees round from jaco)"
