#include "opac/training/training_state.hpp"

namespace opac {

const char* to_string(TrainingState state) {
  switch (state) {
    case TrainingState::kIdle: return "idle";
    case TrainingState::kTraining: return "training";
    case TrainingState::kPaused: return "paused";
    case TrainingState::kFinished: return "finished";
    case TrainingState::kDiverged: return "diverged";
  }
  return "unknown";
}

bool diverged(const TrainerProgress& progress) { return progress.diverged; }

TrainingState training_state(const TrainerProgress& progress, bool training, bool paused) {
  if (training) return TrainingState::kTraining;
  if (diverged(progress)) return TrainingState::kDiverged;
  if (progress.step >= progress.total_steps) return TrainingState::kFinished;
  if (paused) return TrainingState::kPaused;
  return TrainingState::kIdle;
}

}  // namespace opac
