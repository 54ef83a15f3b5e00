# Hopper for a real robot's differences: the nominal Hopper (../hopper.yaml)
# trained under randomised masses and friction (+-30%), an action latency
# of 0 or 1 control periods, observation noise and pushes. Its observation
# adds the last two actions (a policy under latency needs to know what it
# has sent and not yet seen act). Every term is described in docs/tasks.md.
#   opac_train --task config/tasks/robust/hopper.yaml --preset opac_mean ...
name: hopper_robust
model: hopper.xml
frame_skip: 4
episode_limit: 1000
expect: {obs_dim: 17, act_dim: 3}
reset_noise:
  - {joints: all, position: {uniform: 0.005}, velocity: {uniform: 0.005}}
randomize:
  - {term: body_mass, bodies: all, scale: [0.7, 1.3]}                  # each body, inertia with it
  - {term: friction, geoms: all, scale: [0.7, 1.3]}                    # each geom, the floor too
  - {term: action_latency, periods: [0, 1]}                            # per episode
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
