# ros_control controllers for the example arm, to take opac_policy's command
# (docs/your_robot.md#onto-ros_control). Load them into your robot's
# controller_manager (its hardware interface exposes the joints shoulder and
# elbow with effort and position interfaces):
#   rosparam load examples/reacher_arm/ros_control.yaml
#   rosrun controller_manager spawner joint_state_controller arm_controller            # reach.yaml (motors)
#   rosrun controller_manager spawner joint_state_controller arm_position_controller   # reach_robust.yaml (servos)
# The joints are listed in the spec's actuator order, which is the order of
# opac_policy's command.

joint_state_controller:          # /joint_states, which opac_policy reads
  type: joint_state_controller/JointStateController
  publish_rate: 100              # at least the spec's control rate (50 Hz)

arm_controller:                  # reach.yaml's motors: efforts in N m
  type: effort_controllers/JointGroupEffortController
  joints: [shoulder, elbow]

arm_position_controller:         # reach_robust.yaml's position servos: joint targets in rad
  type: position_controllers/JointGroupPositionController
  joints: [shoulder, elbow]
