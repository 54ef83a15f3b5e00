// Benchmark (not a test): what a spec's randomisation at reset costs beside
// a training step, on Walker2d. One training step is what opac_train does
// per environment step at the run defaults (one learner thread): a control
// step of the task and one gradient update of opac_mean at its run
// setting. The randomisation is config/tasks/walker2d.yaml with the
// terms of a robust variant (every body's mass, every geom's friction, the
// joints' damping and armature, the actuators' gains, a latency, encoder
// offsets and a push), whose reset restores the nominal model, draws every
// term and recomputes the model's constants (mj_setConst).
//
// usage: opac_bench_randomization [--resets N] [--updates N]
// prints:
//   bench randomization task=walker2d reset_us=<nominal> randomized_reset_us=<r> extra_us=<r - nominal>
//         training_step_us=<t> extra_pct_of_step=<100 (r - nominal) / t> extra_pct_per_step=<the same over
//         a 1000-step episode>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "random_transitions.hpp"
#include "opac/learner/learner.hpp"
#include "opac/learner/replay_buffer.hpp"
#include "opac/training/run_defaults.hpp"
#include "opac/sim/task_registry.hpp"
#include "opac/util/blas_threads.hpp"

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

const char* kRobustTerms =
    "\nrandomize:\n"
    "  - {term: body_mass, bodies: all, scale: [0.7, 1.3]}\n"
    "  - {term: friction, geoms: all, scale: [0.7, 1.3]}\n"
    "  - {term: joint_damping, joints: all, scale: [0.5, 1.5]}\n"
    "  - {term: joint_armature, joints: all, scale: [0.8, 1.2]}\n"
    "  - {term: actuator_gain, actuators: all, scale: [0.9, 1.1]}\n"
    "  - {term: action_latency, periods: [0, 1]}\n"
    "  - {term: joint_offset, joints: all, range: [-0.01, 0.01]}\n"
    "  - {term: push, body: torso, velocity: [0.5, 0.5, 0.5], interval: [1, 3]}\n";

// Median seconds per reset over rounds of `n` resets.
double reset_seconds(opac::MujocoTask& task, int n) {
  std::vector<double> rounds;
  uint64_t seed = 0;
  for (int r = 0; r < 9; ++r) {
    const auto start = Clock::now();
    for (int i = 0; i < n; ++i) task.reset(seed++);
    rounds.push_back(seconds_since(start) / n);
  }
  std::sort(rounds.begin(), rounds.end());
  return rounds[rounds.size() / 2];
}

int count(const char* flag, const char* text) {
  const int v = std::atoi(text);
  if (v < 1) {
    std::fprintf(stderr, "opac_bench_randomization: %s takes a positive count\n", flag);
    std::exit(2);
  }
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  int resets = 2000, updates = 300;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--resets") resets = count("--resets", argv[i + 1]);
    else if (a == "--updates") updates = count("--updates", argv[i + 1]);
    else {
      std::fprintf(stderr, "usage: opac_bench_randomization [--resets N] [--updates N]\n");
      return 2;
    }
  }
  opac::set_blas_threads(1);
  const opac::TaskSpec spec = opac::find_task_spec("walker2d");
  opac::MujocoTask nominal(spec);
  opac::TaskOptions options;
  options.randomize = true;
  opac::MujocoTask robust(opac::task_spec_from_text(spec.text + kRobustTerms, spec.file), options);
  const double nominal_reset = reset_seconds(nominal, resets), robust_reset = reset_seconds(robust, resets);

  // One training step: a control step and one update of the run default.
  const int obs = nominal.info().obs_dim, act = nominal.info().act_dim;
  opac::LearnerConfig config = opac::run_learner_config("opac_mean", obs, act);
  config.threads = 1;
  opac::Learner learner(config);
  opac::ReplayBuffer buffer(obs, act, 10000, 1);
  opac_bench::fill_with_random_transitions(buffer, obs, act, 10000);
  opac::Batch<float> batch;
  std::vector<double> action(static_cast<size_t>(act));
  std::vector<float> obs_f(static_cast<size_t>(obs)), action_f(static_cast<size_t>(act));
  for (int i = 0; i < 20; ++i) {
    buffer.sample(config.batch_size, batch);
    learner.update(batch);
  }
  std::vector<double> rounds;
  nominal.reset(1);
  for (int r = 0; r < 5; ++r) {
    const auto start = Clock::now();
    for (int i = 0; i < updates; ++i) {
      for (int k = 0; k < obs; ++k) obs_f[static_cast<size_t>(k)] = static_cast<float>(nominal.observation()[static_cast<size_t>(k)]);
      learner.act(obs_f.data(), action_f.data(), false);
      for (int k = 0; k < act; ++k) action[static_cast<size_t>(k)] = action_f[static_cast<size_t>(k)];
      if (nominal.step(action).done()) nominal.reset(static_cast<uint64_t>(i));
      buffer.sample(config.batch_size, batch);
      learner.update(batch);
    }
    rounds.push_back(seconds_since(start) / updates);
  }
  std::sort(rounds.begin(), rounds.end());
  const double step = rounds[rounds.size() / 2];
  const double extra = robust_reset - nominal_reset;
  std::printf("bench randomization task=walker2d precision=%s reset_us=%.2f randomized_reset_us=%.2f extra_us=%.2f "
              "training_step_us=%.1f extra_pct_of_step=%.3f extra_pct_per_step=%.5f\n",
              opac::to_string(config.precision).c_str(), 1e6 * nominal_reset, 1e6 * robust_reset, 1e6 * extra, 1e6 * step,
              100 * extra / step, 100 * extra / step / 1000);
  return 0;
}
