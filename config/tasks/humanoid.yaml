# Humanoid: a 3D biped that walks forward (Gym Humanoid-v2).
name: humanoid
model: humanoid.xml
frame_skip: 5
episode_limit: 1000
expect: {obs_dim: 376, act_dim: 17}
reset_noise:
  - {joints: all, position: {uniform: 0.01}, velocity: {uniform: 0.01}}
observation:
  - {term: joint_positions, joints: all, exclude_root: [x, y]}
  - {term: joint_velocities, joints: all}
  # All bodies, the world's included (as in Gym -v2).
  - {term: com_inertia}
  - {term: com_velocity}
  - {term: actuator_forces}
  - {term: contact_forces, bodies: all}
reward:
  - {term: velocity, of: {center_of_mass: x}, weight: 1.25}
  - {term: control_cost, weight: -0.1}
  - {term: contact_cost, bodies: all, weight: -0.5e-6, limit: 10}
  - {term: alive, weight: 5}
termination:
  - {term: range, of: {joint: root, coordinate: z}, inside: [1.0, 2.0], bounds: closed}
