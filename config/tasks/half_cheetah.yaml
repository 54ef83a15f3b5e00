# HalfCheetah: a planar cat-like runner (Gym HalfCheetah-v2); never terminal.
name: half_cheetah
model: half_cheetah.xml
frame_skip: 5
episode_limit: 1000
expect: {obs_dim: 17, act_dim: 6}
reset_noise:
  - {joints: all, position: {uniform: 0.1}, velocity: {normal: 0.1}}
observation:
  - {term: joint_positions, joints: all, exclude_root: [x]}
  - {term: joint_velocities, joints: all}
reward:
  - {term: velocity, of: {joint: rootx}, weight: 1}
  - {term: control_cost, weight: -0.1}
