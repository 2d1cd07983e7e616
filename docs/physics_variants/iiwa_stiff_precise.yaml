# Physics-validation variant: iiwa at 4000 N/m and 0.05 mm
name: iiwa_stiff_precise
model: robosuite:IIWA
stiffness_n_per_m: 4000
repeatability_mm: 0.05
base:
  pos_m: [0.0, 0.6, 0.0]
  rpy_deg: [0, 0, -90]
tool:
  pos_m: [0.0, 0.0, 0.1]
  rpy_deg: [0, 0, 0]
description: iiwa at 4000 N/m and 0.05 mm
