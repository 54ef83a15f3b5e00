# Walker2d: a planar biped that walks forward (Gym Walker2d-v2).
name: walker2d
model: walker2d.xml          # beside this spec, else the model directory
frame_skip: 4                # 4 x 0.002 s: a control step of 8 ms
episode_limit: 1000
expect: {obs_dim: 17, act_dim: 6}
reset_noise:
  - {joints: all, position: {uniform: 0.005}, velocity: {uniform: 0.005}}
observation:
  - {term: joint_positions, joints: all, exclude_root: [x]}   # qpos[1:]
  - {term: joint_velocities, joints: all, clip: 10}
reward:
  - {term: velocity, of: {joint: rootx}, weight: 1}          # forward speed
  - {term: alive, weight: 1}
  - {term: control_cost, weight: -0.001}
termination:
  - {term: range, of: {joint: rootz}, inside: [0.8, 2.0]}     # torso height
  - {term: range, of: {joint: rooty}, inside: [-1.0, 1.0]}    # torso angle
