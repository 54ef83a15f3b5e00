// What the trainer's files (trainer.cpp, trainer_evaluation.cpp,
// trainer_checkpoints.cpp) share, internal to src/training: the streams of
// seeds taken from a run's seed, the retry of an episode that its
// environment interrupted, and the best of a run's evaluations.
#pragma once

#include <cstdint>
#include <vector>

#include "opac/sim/environment.hpp"
#include "opac/training/evaluation.hpp"

namespace opac {
namespace trainer_detail {

inline uint64_t mix(uint64_t a, uint64_t b) {
  uint64_t z = a * 0x9e3779b97f4a7c15ULL + b + 0x632be59bd9b4e019ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// The seed tags: every stream of seeds taken from the run's seed is mixed
// with a tag of its own, so that the streams differ. The word tags are four
// ASCII letters read as one big-endian number.
constexpr uint64_t kTrainerRngTag = 1;    // the trainer's generator (its uniform random actions)
constexpr uint64_t kReplayBufferTag = 2;  // the replay buffer's sampling generator
// "tran": training episode k is (seed, tag + 2k); the stride 2 is as the
// first trainer had it, kept so that runs repeat.
constexpr uint64_t kTrainEpisodeTag = 0x7472616eULL;
constexpr uint64_t kEvalEpisodeTag = 0x6576616cULL;   // "eval": evaluation episode i (seed ^ tag, i)
constexpr uint64_t kValueEpisodeTag = 0x76616c75ULL;  // "valu": value-diagnostic episode i (seed ^ tag, i)
// The value diagnostics' policy noise at step n: (seed ^ "valu", n + 2^32),
// above every value-episode index.
constexpr uint64_t kValueNoiseOffset = 0x100000000ULL;

// Runs `f`, again while the environment interrupts it (at most
// kInterruptionRetries times; the last interruption propagates).
constexpr int kInterruptionRetries = 5;
template <typename F>
auto retry_interrupted(F&& f) {
  for (int attempt = 1;; ++attempt) {
    try {
      return f();
    } catch (const EnvironmentInterrupted&) {
      if (attempt > kInterruptionRetries) throw;
    }
  }
}

// The best evaluation of `evaluations` (highest mean, the earliest of
// ties), or nullptr.
inline const EvaluationResult* best_of(const std::vector<EvaluationResult>& evaluations) {
  const EvaluationResult* best = nullptr;
  for (const auto& e : evaluations) {
    if (best == nullptr || e.mean > best->mean) best = &e;
  }
  return best;
}

}  // namespace trainer_detail
}  // namespace opac
