# InvertedPendulum: balance a pole on a cart (Gym InvertedPendulum-v2).
name: inverted_pendulum
model: inverted_pendulum.xml
frame_skip: 2
episode_limit: 1000
expect: {obs_dim: 4, act_dim: 1}
reset_noise:
  - {joints: all, position: {uniform: 0.01}, velocity: {uniform: 0.01}}
observation:
  - {term: joint_positions, joints: all}
  - {term: joint_velocities, joints: all}
reward:
  - {term: alive, weight: 1}
termination:
  - {term: non_finite_state}
  - {term: range, of: {joint: hinge}, inside: [-0.2, 0.2], bounds: closed}
