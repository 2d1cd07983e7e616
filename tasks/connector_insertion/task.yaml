# A latching rectangular plug: the hook snaps under the socket lip, so the plug must
# shift sideways (release play) before it can come straight out.
name: connector_insertion
description: 10x6 mm latching plug, 10 mm deep socket; the hook must clear the lip first
geometry:
  kind: connector_insertion
  plug_size_mm: [10.0, 6.0, 16.0]
  clearance_mm: 0.2
  socket_depth_mm: 10.0
  hook_protrusion_mm: 1.0
  hook_height_mm: 2.0
  hook_top_gap_mm: 0.5
  lip_height_mm: 2.0
  release_play_mm: 1.6
  wall_mm: 3.0
goal_cloud:
  center_mm: [0.0, 0.0, 40.0]
  half_extent_mm: [15.0, 15.0, 8.0]
env:
  max_step_mm: 2.0
  max_steps: 100
  collision_tolerance_mm: 0.02
  goal_tolerance_mm: 2.0
  distance_unit_mm: 10.0
ppo:
  frames: 6000000
  n_envs: 256
  frames_per_batch: 8192
  minibatch_size: 4096
  epochs: 4
  lr: 0.001
  entropy_coeff: 0.001
  init_std: 0.2
