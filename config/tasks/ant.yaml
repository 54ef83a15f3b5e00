# Ant: a four-legged robot that walks forward (Gym Ant-v2).
name: ant
model: ant.xml
frame_skip: 5
episode_limit: 1000
expect: {obs_dim: 111, act_dim: 8}
reset_noise:
  - {joints: all, position: {uniform: 0.1}, velocity: {normal: 0.1}}
observation:
  - {term: joint_positions, joints: all, exclude_root: [x, y]}   # qpos[2:]
  - {term: joint_velocities, joints: all}
  # Contact forces of all 14 bodies, the world's included (as in Gym -v2).
  - {term: contact_forces, bodies: all, clip: 1}
reward:
  - {term: velocity, of: {body_position: torso, axis: x}, weight: 1}
  - {term: control_cost, weight: -0.5}
  - {term: contact_cost, bodies: all, clip: 1, weight: -0.0005}
  - {term: alive, weight: 1}
termination:
  - {term: non_finite_state}
  - {term: range, of: {joint: root, coordinate: z}, inside: [0.2, 1.0], bounds: closed}
