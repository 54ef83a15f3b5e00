# test/policy_node.test: examples/reacher_arm/reach.yaml with its URDF read
# from the parameter robot_description. Reach: the two-link arm of two_link_arm.urdf brings its tool to a target
# drawn anew each episode (in the manner of Gym's Reacher). Every term is
# described in docs/tasks.md.
name: reach
model: param:robot_description     # the URDF of the ROS parameter, in the node's namespace
urdf:
  base: fixed
  actuators:                       # ctrl ranges from the URDF's effort limits
    - {joint: shoulder, gear: 1}
    - {joint: elbow, gear: 1}
control_period: 0.02               # 50 Hz
episode_limit: 200                 # 4 s
reset_noise:
  - {joints: all, position: {uniform: 0.1}, velocity: {uniform: 0.05}}
targets:
  - {name: goal, low: [-0.4, -0.4, 0.05], high: [0.4, 0.4, 0.05]}
observation:
  - {term: joint_positions, joints: all}
  - {term: joint_velocities, joints: all}
  - {term: body_position, body: tool, frame: base}
  - {term: target_position, target: goal, frame: base}
reward:
  - {term: distance, from: {body: tool}, to: {target: goal}, weight: -1}
  - {term: tolerance, of: {distance: [{body: tool}, {target: goal}]}, bounds: [0, 0.02], margin: 0.1, weight: 0.2}
  - {term: control_cost, weight: -0.05}
termination:
  - {term: non_finite_state}
