// A trained policy as a controller of a robot, ROS-free (opac_policy is its
// node): the checkpoint's policy and the checkpoint's task spec. From a
// robot's joint states (by joint name), its base pose and the targets it
// builds the spec's observation, through the same terms as the simulation
// (the joint state is put into the model and its kinematics computed), and
// turns the policy's action into a command in the actuators' units,
// clamped to their control ranges: torques (forces) for motors, joint
// targets for position actuators. It keeps the spec's history terms from
// the states it is given, as the simulation kept them in training.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "opac/training/evaluation.hpp"
#include "opac/learner/policy.hpp"
#include "opac/sim/mujoco_task.hpp"

namespace opac {

// A robot's state: joint positions and velocities by name (a JointState),
// and for a floating base its pose in the world (x y z, qw qx qy qz).
struct RobotState {
  std::vector<std::string> names;
  std::vector<double> position;
  std::vector<double> velocity;  // empty: all zero
  bool has_base_pose = false;
  std::array<double, 7> base_pose{0, 0, 0, 1, 0, 0, 0};
  std::vector<std::array<double, 3>> targets;  // world positions, in the spec's order
};

// The policy and the task of a checkpoint.
struct CheckpointPolicy {
  TaskSpec spec;                 // rebuilt from the checkpoint's copy
  std::unique_ptr<Policy> policy;
  std::string task;
  std::string preset;
  uint64_t run_seed = 0;                      // its learner's (and run's) seed
  int64_t step = 0;                           // the training step it was written at
  std::vector<EvaluationResult> evaluations;  // its run's periodic evaluations up to then
};

// Reads a checkpoint's policy (under policy checkpoints, the one kept) and
// spec (for a checkpoint written before checkpoints carried their spec, the
// shipped spec of its task's name).
// Throws std::runtime_error for a file that is not a checkpoint, or an old
// one of a task with no spec of that name.
CheckpointPolicy read_checkpoint_policy(const std::string& path);

class PolicyController {
 public:
  // Throws std::invalid_argument when the spec's observation needs terms a
  // robot cannot give (naming them and their lines) or the policy does not
  // fit the task.
  PolicyController(std::unique_ptr<MujocoTask> task, std::unique_ptr<Policy> policy);

  const EnvironmentInfo& info() const { return task_->info(); }
  const MujocoTask& task() const { return *task_; }
  // The joints whose positions (and velocities) the observation reads, by name.
  const std::vector<std::string>& needed_joints() const { return needed_joints_; }
  // Whether the observation needs the floating base's pose (tf).
  bool needs_base_pose() const { return free_joint_ >= 0; }
  // The base body's name (the frame of a floating base).
  std::string base_body_name() const;
  std::vector<std::string> target_names() const;

  // The command for a state, in actuator units and clamped to the control
  // ranges; also remembers the action as the previous one. Throws
  // std::invalid_argument, changing nothing, when a needed joint is
  // missing (naming it), a value is not finite, or lengths disagree.
  const std::vector<double>& command(const RobotState& state);
  // The observation the last command was computed from.
  const std::vector<double>& observation() const { return obs_; }
  // Forget the previous action and the history (a new episode, or after
  // the watchdog): the next command starts them afresh, as a reset does.
  void reset_previous_action();

  // Whether some actuator is a position actuator (its command is a target).
  bool has_position_actuators() const;
  // Remembers the finite positions of the position actuators' joints in a
  // joint state (any names and order; others are ignored).
  void remember_positions(const std::vector<std::string>& names, const std::vector<double>& positions);
  // The command to send while the policy cannot drive: `motor_safe` for
  // motors, and for a position actuator the last position remembered of its
  // joint (holding the robot where it is; never a zero target), clamped to
  // its range. false, writing nothing, while a position actuator's joint has
  // no position remembered yet: then nothing may be sent.
  bool safe_command(const std::vector<double>& motor_safe, std::vector<double>& out) const;

 private:
  // Where each of needed_joints_ stands in a joint state's names; throws
  // std::invalid_argument naming those it lacks.
  const std::vector<size_t>& joint_state_indices(const std::vector<std::string>& names);

  std::unique_ptr<MujocoTask> task_;
  std::unique_ptr<Policy> policy_;
  MjDataPtr data_;
  std::vector<std::string> needed_joints_;
  std::vector<int> needed_ids_;  // joint ids of needed_joints_
  // The joint state's names last seen, and where each of needed_joints_
  // stands in them.
  std::vector<std::string> indexed_names_;
  std::vector<size_t> needed_indices_;
  int free_joint_ = -1;
  std::vector<double> previous_action_, action_, command_, obs_;
  ObservationHistory history_;
  bool history_fresh_ = true;
  std::vector<std::string> position_joint_names_;  // per actuator: its servo's joint ("" for a motor)
  std::vector<double> measured_;       // per actuator: its joint's last position (position actuators)
  std::vector<bool> has_measured_;
};

}  // namespace opac
