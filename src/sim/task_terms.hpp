// The terms of a task spec, compiled against a MuJoCo model (internal to
// src/sim): observation terms, reward terms, termination terms, reset noise
// and per-episode targets. docs/tasks.md describes each term; every name a
// term uses is checked against the model when it is compiled.
#pragma once

#include <mujoco/mujoco.h>

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "opac/sim/observation_history.hpp"
#include "opac/util/random.hpp"
#include "spec_yaml.hpp"

namespace opac {
namespace terms {

// What a term reads: the simulation, the previous action and the episode's
// targets.
struct State {
  const mjModel* m = nullptr;
  const mjData* d = nullptr;
  const std::vector<double>* previous_action = nullptr;     // in [-1, 1]
  const std::vector<std::array<double, 3>>* targets = nullptr;  // world positions
  int base_body = 0;
  double dt = 0;
};

// A scalar of the state: a joint coordinate, a body's position, the centre
// of mass, a distance, an uprightness, ...
class Quantity {
 public:
  virtual ~Quantity() = default;
  virtual double value(const State& s) const = 0;
};

// Where a robot (not the simulation) gets an observation term from.
enum class Source {
  kJointState,     // sensor_msgs/JointState (positions, velocities of named joints)
  kKinematics,     // forward kinematics of the joint state and the base pose (tf)
  kPreviousAction, // the controller's own last command
  kTarget,         // a target's position (tf)
  kSimulationOnly, // contact forces, actuator forces, sensors: no robot gives them here
};

enum class NoiseKind { kNone, kUniform, kNormal };

class ObservationTerm {
 public:
  virtual ~ObservationTerm() = default;
  virtual int size() const = 0;
  virtual void write(const State& s, double* out) const = 0;
  std::string kind;  // the spec's `term:`
  std::string name;  // its `name:`, else its kind (what a history term's `of` names)
  int line = 0;      // where the spec defines it
  Source source = Source::kSimulationOnly;
  bool uses_free_joint_velocity = false;  // velocities of a floating base (tf gives none)
  // Observation noise (`noise:`), added in training only.
  NoiseKind noise = NoiseKind::kNone;
  double noise_scale = 0;
  // For joint_positions: the qpos address each value reads (an encoder
  // offset is added to these); empty for other terms.
  std::vector<int> qpos_addresses;
  // A history term: its values come from an ObservationHistory, not write().
  bool history = false;
};

class RewardTerm {
 public:
  virtual ~RewardTerm() = default;
  // Called before the physics steps (for terms that pay for a change).
  virtual void before_step(const State&) {}
  // weight x value, as the term defines its weighting.
  virtual double contribution(const State& s) const = 0;
  std::string kind;
};

class TerminationTerm {
 public:
  virtual ~TerminationTerm() = default;
  virtual bool terminal(const State& s) const = 0;
  std::string kind;
};

// Reset noise of one joint group: qpos and qvel addresses and their noise.
struct ResetNoise {
  std::vector<int> qpos, qvel;
  NoiseKind position = NoiseKind::kNone, velocity = NoiseKind::kNone;
  double position_scale = 0, velocity_scale = 0;
  void apply(mjData* d, Random& rng) const;
};

// A point drawn anew each episode, uniformly in a box of the world (or of
// the base body's initial frame: the base of a fixed robot does not move).
struct Target {
  std::string name;
  std::array<double, 3> low{}, high{};
};

struct CompiledTerms {
  std::vector<std::unique_ptr<ObservationTerm>> observation;
  std::vector<std::unique_ptr<RewardTerm>> reward;
  std::vector<std::unique_ptr<TerminationTerm>> termination;
  std::vector<ResetNoise> reset_noise;
  std::vector<Target> targets;
  std::vector<int> obs_offset;  // where each observation term starts in the observation
  std::vector<HistoryTermLayout> history;
  int base_body = 0;
  int obs_dim = 0;
};

// Compiles the spec's observation, reward, termination, reset_noise and
// targets against the model. Throws TaskSpecError naming the file, the line
// and, for an unknown name, the names that exist.
CompiledTerms compile_terms(const spec::Node& root, const mjModel* m);

// The names of the model's objects of one type, in id order.
std::vector<std::string> object_names(const mjModel* m, mjtObj type);

// The id of a named object of `type`; an unknown name is an error at `at`
// that lists the names of that type.
int lookup(const mjModel* m, mjtObj type, const std::string& name, const spec::Node& at);

// `all`, a name or a list of names of `type` (the spec's map[key]), as ids;
// `all` skips the world body.
std::vector<int> object_ids(const mjModel* m, mjtObj type, const spec::Node& map, const std::string& key);

// The qvel addresses (dofs) of joints, in order.
std::vector<int> qvel_addresses(const mjModel* m, const std::vector<int>& joints);

// A position servo: a fixed gain kp > 0 and an affine bias -kp q - kv qdot
// (MuJoCo's position actuator, and a spec's `type: position`).
bool is_position_servo(const mjModel* m, int actuator);

// A noise given as {uniform: scale} or {normal: scale} (scale >= 0).
NoiseKind read_noise(const spec::Node& n, const std::string& what, double& scale);

}  // namespace terms
}  // namespace opac
