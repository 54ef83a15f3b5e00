// A task on a MuJoCo model, defined by a task spec (task_spec.hpp,
// docs/tasks.md): the spec's observation, reward and termination terms and
// reset noise, compiled against the model once, then evaluated each step.
// The six benchmark tasks are specs too (config/tasks/).
//
// One control step: ctrl = low + (clip(a, -1, 1) + 1) (high - low) / 2;
// with randomisation (TaskOptions::randomize), the spec's randomize terms
// act first (pushes, terms drawn on an interval, the action latency's
// queue); mj_step frame_skip times; mj_rnePostConstraint so that cfrc_ext holds the
// real contact forces. Quantities read "after" the step are read from mjData
// as mj_step leaves it, as Gym does. A step in which MuJoCo had to reset a
// diverged (NaN or exploding) state ends the episode as terminal.
#pragma once

#include <mujoco/mujoco.h>

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "opac/sim/environment.hpp"
#include "opac/sim/mujoco_ptr.hpp"
#include "opac/sim/observation_history.hpp"
#include "opac/sim/task_spec.hpp"
#include "opac/util/random.hpp"

namespace opac {

// Loads an MJCF file; throws std::runtime_error with MuJoCo's message.
MjModelPtr load_mujoco_model(const std::string& path);

// How to build a task from its spec, beyond the spec itself.
struct TaskOptions {
  std::string model_path;  // instead of the spec's model ("" keeps it)
  std::string model_text;  // the model's text, for a spec whose model is a ROS parameter
  int episode_limit = 0;   // instead of the spec's (0 keeps it)
  // Apply the spec's `randomize:` terms and its observation noise (a
  // training environment). false: the nominal task (evaluation, a robot's
  // controller); the terms are still checked.
  bool randomize = false;
};

// An observation term a robot cannot give (opac_policy refuses the spec).
struct UnavailableTerm {
  std::string term;
  int line = 0;
  std::string why;
};

class MujocoTask : public Environment {
 public:
  // Compiles the spec against its model. Throws TaskSpecError (a
  // std::runtime_error) naming the spec's file and line.
  explicit MujocoTask(const TaskSpec& spec, const TaskOptions& options = {});
  ~MujocoTask() override;

  const EnvironmentInfo& info() const override { return info_; }
  const std::vector<double>& reset(uint64_t seed) override;
  StepResult step(const std::vector<double>& action) override;
  const std::vector<double>& observation() const override { return obs_; }
  int steps() const override { return steps_; }

  const TaskSpec& spec() const { return spec_; }
  const mjModel* model() const { return model_.get(); }
  const mjData* data() const { return data_.get(); }
  int frame_skip() const { return frame_skip_; }
  bool episode_over() const { return over_; }
  // The episode's targets (world positions), in the spec's order.
  const std::vector<std::array<double, 3>>& targets() const { return targets_; }
  std::vector<std::string> target_names() const;
  // The spec's base body (its `base:`, else the world's first child).
  int base_body() const;
  // Per actuator, the joint a position actuator (gain kp, bias -kp q - kv
  // qdot) drives, or -1 for any other actuator.
  const std::vector<int>& position_actuator_joints() const { return position_joints_; }
  // The control that holds the robot where it is in `d`: a position
  // actuator's joint position, other actuators' 0, each clamped to its range.
  std::vector<double> hold_control(const mjData* d) const;
  // A fresh history of the spec's history terms (empty without them).
  ObservationHistory make_history() const;
  // Whether this task applies the spec's randomisation, and this episode's
  // action latency in control periods.
  bool randomizes() const { return randomize_; }
  int action_latency() const;

  // Puts the simulation into state (qpos, qvel), recomputes the kinematics
  // and the observation; the episode goes on (for tests and tools). Throws
  // on wrong lengths.
  void set_state(const std::vector<double>& qpos, const std::vector<double>& qvel);
  // Whether the current state is terminal for this task.
  bool terminal_state() const;

  // The observation of another state of this model (a robot's, rebuilt
  // from its joint states and base pose), with the given previous action
  // and targets. `d` must have its kinematics computed. History terms' slots
  // are left as they are: the caller's ObservationHistory writes them.
  void observation_of(const mjData* d, const std::vector<double>& previous_action,
                      const std::vector<std::array<double, 3>>& targets, std::vector<double>& obs) const;
  // The observation terms a robot cannot give from JointState and tf.
  std::vector<UnavailableTerm> terms_a_robot_cannot_give() const;

 private:
  // The kinematics of the current state and its observation (history slots
  // as they are).
  void compute_observation();
  // compute_observation, then the history's slots (set_state).
  void refresh_observation();
  // The observation after a reset or a step: perturbed (with
  // randomisation), then the history's slots.
  void observe(bool reset);
  int divergence_warnings() const;
  double reward() const;

  struct Terms;
  TaskSpec spec_;
  MjModelPtr model_;
  MjDataPtr data_;
  std::unique_ptr<Terms> terms_;
  EnvironmentInfo info_;
  int frame_skip_ = 1;
  std::vector<double> obs_;
  std::vector<double> previous_action_;
  std::vector<std::array<double, 3>> targets_;
  Random rng_;
  bool randomize_ = false;
  std::vector<int> position_joints_;
  int steps_ = 0;
  bool started_ = false;
  bool over_ = false;
};

}  // namespace opac
