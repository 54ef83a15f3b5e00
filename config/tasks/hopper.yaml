# Hopper: a planar one-legged robot that hops forward (Gym Hopper-v2).
name: hopper
model: hopper.xml
frame_skip: 4
episode_limit: 1000
expect: {obs_dim: 11, act_dim: 3}
reset_noise:
  - {joints: all, position: {uniform: 0.005}, velocity: {uniform: 0.005}}
observation:
  - {term: joint_positions, joints: all, exclude_root: [x]}
  - {term: joint_velocities, joints: all, clip: 10}
reward:
  - {term: velocity, of: {joint: rootx}, weight: 1}
  - {term: alive, weight: 1}
  - {term: control_cost, weight: -0.001}
termination:
  - {term: non_finite_state}
  - {term: state_bound, limit: 100, exclude_root: [x, z]}     # |qpos[2:]|, |qvel| < 100
  - {term: range, of: {joint: rootz}, inside: [0.7, null]}    # height above 0.7
  - {term: range, of: {joint: rooty}, inside: [-0.2, 0.2]}    # |angle| < 0.2
