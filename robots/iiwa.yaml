# KUKA LBR iiwa 14 R820; the paper's values: 2500 N/m, ±0.15 mm.
name: iiwa
model: robosuite:IIWA
stiffness_n_per_m: 2500
repeatability_mm: 0.15
base:
  pos_m: [0.0, 0.6, 0.0]
  rpy_deg: [0, 0, -90]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: KUKA LBR iiwa 14 R820
