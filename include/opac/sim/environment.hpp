// The abstract environment the trainer is written against: the in-process
// MuJoCo tasks implement it, and so does the ROS agent's proxy of a sim node.
//
// Actions arrive in [-1, 1]^act_dim; an environment maps them linearly onto
// its actuators' control ranges. An episode ends either in a true terminal
// state (`terminal`) or by the time limit (`truncated`), never both.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace opac {

struct EnvironmentInfo {
  std::string name;
  int obs_dim = 0;
  int act_dim = 0;
  std::vector<double> ctrl_low;   // per actuator, what action -1 maps to
  std::vector<double> ctrl_high;  // per actuator, what action +1 maps to
  std::vector<std::string> joint_names;
  std::vector<std::string> actuator_names;
  double dt = 0;           // seconds of simulated time per control step
  int episode_limit = 0;   // control steps before truncation
  std::string spec_hash;   // the task spec's hash ("" where unknown)
  std::string spec_file;   // the task spec's file, absolute ("" where unknown)
  std::string spec_text;   // the task spec's YAML ("" where unknown)
};

struct StepResult {
  double reward = 0;
  bool terminal = false;
  bool truncated = false;
  bool done() const { return terminal || truncated; }
};

// Thrown by step() when the environment went away in the middle of an
// episode (a sim node that died or restarted): the step did not happen, the
// episode is lost, and the next reset() starts afresh once it is back.
class EnvironmentInterrupted : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// What is wrong with `action` for the environment `info` describes: its
// length, or its first NaN or infinite value (named by index and actuator);
// "" when it can be stepped. Values outside [-1, 1] are fine (clipped).
std::string action_problem(const EnvironmentInfo& info, const std::vector<double>& action);

class Environment {
 public:
  virtual ~Environment() = default;

  virtual const EnvironmentInfo& info() const = 0;

  // Starts an episode; the reset noise comes from a generator seeded with
  // `seed`. Returns the first observation.
  virtual const std::vector<double>& reset(uint64_t seed) = 0;

  // One control step with `action` (act_dim values in [-1, 1]). Throws
  // std::invalid_argument, without stepping, on a wrong length, NaN or Inf,
  // std::logic_error after the episode ended (until reset), and
  // EnvironmentInterrupted when the environment went away mid-episode.
  virtual StepResult step(const std::vector<double>& action) = 0;

  // The current observation (after reset or the last step).
  virtual const std::vector<double>& observation() const = 0;

  // Control steps taken in this episode.
  virtual int steps() const = 0;
};

}  // namespace opac
