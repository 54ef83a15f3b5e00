# test/policy_node.test: the example arm (examples/reacher_arm) driven by
# position servos, holding its tool at a fixed point, with a history of its
# actions: a policy whose command is joint targets.
name: servo_arm
model: ../../examples/reacher_arm/two_link_arm.urdf
urdf:
  base: fixed
  actuators:
    - {joint: shoulder, type: position, kp: 2.0, kv: 0.1}
    - {joint: elbow, type: position, kp: 1.0, kv: 0.05}
control_period: 0.02
episode_limit: 100
reset_noise:
  - {joints: all, position: {uniform: 0.3}, velocity: {uniform: 0.05}}
randomize:
  - {term: action_latency, periods: [0, 1]}
observation:
  - {term: joint_positions, joints: all}
  - {term: joint_velocities, joints: all}
  - {term: history, of: [action], length: 1}
reward:
  - {term: distance, from: {body: tool}, to: [0.3, 0.2, 0.05], weight: -1}
