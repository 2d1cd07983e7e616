# A Ø10 mm steel peg in a 20 mm deep blind hole with 0.2 mm diametral clearance (H11/h9-like fit).
name: peg_in_hole
description: Ø10 mm peg into a 20 mm deep blind hole, 0.2 mm diametral clearance
geometry:
  kind: peg_in_hole
  peg_diameter_mm: 10.0
  peg_length_mm: 40.0
  clearance_mm: 0.2
  hole_depth_mm: 20.0
  block_half_width_mm: 20.0
  wall_segments: 8
goal_cloud:          # where the disassembled peg tip may end up, part frame
  center_mm: [0.0, 0.0, 40.0]
  half_extent_mm: [15.0, 15.0, 8.0]
env:
  max_step_mm: 3.0
  max_steps: 100
  collision_tolerance_mm: 0.02
  goal_tolerance_mm: 2.0
  distance_unit_mm: 10.0
ppo:
  frames: 2000000
  n_envs: 256
  frames_per_batch: 8192
  minibatch_size: 4096
  epochs: 4
  lr: 0.001
  entropy_coeff: 0.001
  init_std: 0.2
