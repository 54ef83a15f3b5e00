# Reach, for the real arm: the two-link arm of two_link_arm.urdf driven by
# position servos (the policy's action is each joint's target), trained
# under an action latency of 0 to 2 control periods, encoder noise and
# offsets, +-20% masses, joint damping and servo gains. The observation
# adds the last two actions, which a policy under latency needs. Every term
# is described in docs/tasks.md; docs/your_robot.md#before-the-real-robot
# says why these terms and in which order.
name: reach_robust
model: two_link_arm.urdf
urdf:
  base: fixed
  actuators:                       # targets in the joints' URDF limits
    - {joint: shoulder, type: position, kp: 2.0, kv: 0.1}
    - {joint: elbow, type: position, kp: 1.0, kv: 0.05}
control_period: 0.02               # 50 Hz
episode_limit: 200                 # 4 s
reset_noise:
  - {joints: all, position: {uniform: 0.1}, velocity: {uniform: 0.05}}
targets:
  - {name: goal, low: [-0.4, -0.4, 0.05], high: [0.4, 0.4, 0.05]}
randomize:
  - {term: action_latency, periods: [0, 2]}                        # 0 to 40 ms
  - {term: body_mass, bodies: all, scale: [0.8, 1.2]}
  - {term: joint_damping, joints: all, scale: [0.5, 1.5]}
  - {term: actuator_kp, actuators: all, scale: [0.8, 1.2]}
  - {term: joint_offset, joints: all, range: [-0.01, 0.01]}         # encoders zeroed by hand
observation:
  - {term: joint_positions, joints: all, noise: {normal: 0.002}}
  - {term: joint_velocities, joints: all, noise: {normal: 0.02}}
  - {term: body_position, body: tool, frame: base}
  - {term: target_position, target: goal, frame: base}
  - {term: history, of: [action], length: 2}
reward:
  - {term: distance, from: {body: tool}, to: {target: goal}, weight: -1}
  - {term: tolerance, of: {distance: [{body: tool}, {target: goal}]}, bounds: [0, 0.02], margin: 0.1, weight: 0.2}
termination:
  - {term: non_finite_state}
