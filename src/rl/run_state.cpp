#include "opac/rl/run_state.hpp"

namespace opac {

const char* to_string(RunState state) {
  switch (state) {
    case RunState::kIdle: return "idle";
    case RunState::kTraining: return "training";
    case RunState::kPaused: return "paused";
    case RunState::kFinished: return "finished";
    case RunState::kDiverged: return "diverged";
  }
  return "unknown";
}

// TrainerProgress has no divergence flag yet: return progress.diverged once
// the trainer's divergence stop sets it.
bool diverged(const TrainerProgress&) { return false; }

RunState run_state(const TrainerProgress& progress, bool training, bool paused) {
  if (training) return RunState::kTraining;
  if (diverged(progress)) return RunState::kDiverged;
  if (progress.step >= progress.total_steps) return RunState::kFinished;
  if (paused) return RunState::kPaused;
  return RunState::kIdle;
}

}  // namespace opac
