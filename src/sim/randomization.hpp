// A task spec's `randomize:` terms and its observation terms' `noise:`
// (internal to src/sim; docs/tasks.md#randomisation describes each term):
// what a training episode draws to differ from the nominal model, so that a
// policy survives a real robot. Every draw comes from the episode's own
// generator (MujocoTask's, seeded by the episode's reset seed), so a run
// stays bit-identical per seed and a spec without terms draws nothing.
//
// At each reset the model is first restored to the nominal one, then every
// term is drawn; a term with an `interval` is drawn again every so many
// seconds of simulated time. The model's derived constants (subtree masses,
// inverse weights, ...) are recomputed after each draw (mj_setConst).
#pragma once

#include <mujoco/mujoco.h>

#include <array>
#include <deque>
#include <vector>

#include "opac/sim/mujoco_ptr.hpp"
#include "opac/util/random.hpp"
#include "spec_yaml.hpp"
#include "task_terms.hpp"

namespace opac {
namespace terms {

// Uniform in [low, high]; low == high is that value, with no draw.
struct Range {
  double low = 0, high = 0;
  double draw(Random& rng) const { return low == high ? low : rng.uniform(low, high); }
};

// A term that scales or offsets model quantities.
struct ModelTerm {
  enum Kind {
    kBodyMass, kBodyCom, kFriction, kJointDamping, kJointArmature, kJointFrictionLoss,
    kActuatorGain, kActuatorKp, kActuatorKv
  };
  Kind kind = kBodyMass;
  std::vector<int> ids;                 // bodies, geoms, dofs or actuators
  Range range;
  std::array<bool, 3> components{true, true, true};  // friction: sliding, torsional, rolling
  bool shared = false;                  // one draw for every named object (else one each)
  double interval = 0;                  // seconds between draws (0: at reset only)
  double next = 0;                      // simulated time of the next draw
  std::vector<double> values;           // the current draw: one per id (three per body for kBodyCom)
  void draw(Random& rng);
  void apply(mjModel* m) const;         // onto a model that holds the nominal values
};

// A force or a velocity impulse on a body, at random intervals.
struct Push {
  int body = 0;
  bool velocity = false;               // a velocity impulse; else a force held for `duration`
  std::array<double, 3> size{};        // per world axis: uniform in [-size, size]
  Range interval;                      // seconds between pushes
  double duration = 0;                 // force: seconds it is held
  double next = 0, release = -1;
};

class Randomization {
 public:
  // Compiles root's `randomize:` and the observation terms' noise against
  // the model. Throws TaskSpecError naming the line.
  static Randomization compile(const spec::Node& root, const mjModel* m, const CompiledTerms& terms, double control_period);

  bool empty() const;
  bool changes_model() const { return !model_terms_.empty(); }
  int latency() const { return latency_; }

  // At reset (after mj_resetData, the reset noise and the targets): the
  // nominal model back, every term drawn, the latency queue filled with
  // `hold` (the control that holds the robot where it is).
  void reset(mjModel* m, Random& rng, const std::vector<double>& hold);
  // Before the physics of a control step whose control the task has just
  // written to d->ctrl: terms and pushes due at d->time, then d->ctrl
  // becomes the control of `latency()` steps before.
  void before_step(mjModel* m, mjData* d, Random& rng);
  // The observation as the policy sees it: encoder offsets, then noise
  // (history slots are left alone).
  void perturb(std::vector<double>& obs, Random& rng) const;

 private:
  void apply_model(mjModel* m);
  void push(const mjModel* m, mjData* d, Push& p, Random& rng);

  std::vector<ModelTerm> model_terms_;
  std::vector<Push> pushes_;
  // Encoder offsets: per joint, the observation indices that read it.
  std::vector<std::vector<int>> offset_indices_;
  std::vector<Range> offset_ranges_;
  std::vector<double> obs_offset_;      // this episode's offsets, per observation index
  // Noise per observation index.
  std::vector<int> noise_index_;
  std::vector<NoiseKind> noise_kind_;
  std::vector<double> noise_scale_;
  bool has_latency_ = false;
  int latency_low_ = 0, latency_high_ = 0, latency_ = 0;
  std::deque<std::vector<double>> queue_;
  MjModelPtr nominal_;                  // the model as compiled (only with model terms)
  MjDataPtr scratch_;                   // mj_setConst's workspace
};

}  // namespace terms
}  // namespace opac
