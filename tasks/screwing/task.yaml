# An M8x1.25 cap screw with 8 mm thread engagement in a tapped block.
name: screwing
description: M8x1.25 cap screw, 8 mm engaged thread; unscrew 6.4 turns before it comes free
geometry:
  kind: screwing
  thread_diameter_mm: 8.0
  pitch_mm: 1.25
  thread_length_mm: 8.0
  clearance_mm: 0.2
  head_diameter_mm: 13.0
  head_height_mm: 5.3
  block_half_width_mm: 15.0
  wall_segments: 8
  thread_tolerance_mm: 0.1
goal_cloud:
  center_mm: [0.0, 0.0, 40.0]
  half_extent_mm: [15.0, 15.0, 8.0]
env:
  max_step_mm: 2.0
  max_rotation_deg: 360.0
  max_steps: 100
  collision_tolerance_mm: 0.02
  goal_tolerance_mm: 2.0
  distance_unit_mm: 10.0
ppo:
  frames: 3000000
  n_envs: 256
  frames_per_batch: 8192
  minibatch_size: 4096
  epochs: 4
  lr: 0.001
  entropy_coeff: 0.001
  init_std: 0.2
