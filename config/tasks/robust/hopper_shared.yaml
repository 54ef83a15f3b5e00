# Hopper for a real robot's differences, as hopper.yaml beside it, but each
# episode scales every body's mass by one draw and every geom's friction by
# one draw (shared: true), where hopper.yaml draws each body and geom on its
# own: a heavier or lighter robot, a slipperier or grippier floor, which is
# what the robustness report's mass and friction axes vary.
#   opac_train --task config/tasks/robust/hopper_shared.yaml --preset opac_mean ...
name: hopper_robust_shared
model: hopper.xml
frame_skip: 4
episode_limit: 1000
expect: {obs_dim: 17, act_dim: 3}
reset_noise:
  - {joints: all, position: {uniform: 0.005}, velocity: {uniform: 0.005}}
randomize:
  - {term: body_mass, bodies: all, scale: [0.7, 1.3], shared: true}   # one scale, inertia with it
  - {term: friction, geoms: all, scale: [0.7, 1.3], shared: true}     # one scale, the floor too
  - {term: action_latency, periods: [0, 1]}                           # per episode
  - {term: push, body: torso, velocity: [0.5, 0.5, 0.5], interval: [1.5, 3]}
observation:
  - {term: joint_positions, joints: all, exclude_root: [x], noise: {normal: 0.02}}
  - {term: joint_velocities, joints: all, clip: 10, noise: {normal: 0.02}}
  - {term: history, of: [action], length: 2}
reward:
  - {term: velocity, of: {joint: rootx}, weight: 1}
  - {term: alive, weight: 1}
  - {term: control_cost, weight: -0.001}
termination:
  - {term: non_finite_state}
  - {term: state_bound, limit: 100, exclude_root: [x, z]}
  - {term: range, of: {joint: rootz}, inside: [0.7, null]}
  - {term: range, of: {joint: rooty}, inside: [-0.2, 0.2]}
