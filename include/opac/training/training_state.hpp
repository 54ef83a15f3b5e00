// The state of a training run as people and clients see it (the agent's
// Status.state): idle, training, paused, finished or diverged.
#pragma once

#include "opac/training/trainer.hpp"

namespace opac {

enum class TrainingState { kIdle, kTraining, kPaused, kFinished, kDiverged };

// "idle", "training", "paused", "finished", "diverged".
const char* to_string(TrainingState state);

// Whether the run's learning has diverged (the trainer's divergence stop,
// TrainerProgress::diverged, read here and nowhere else).
bool diverged(const TrainerProgress& progress);

// The state of a run from the trainer's progress and what its driver knows:
// `training`, a train() call is running or about to start; `paused`, the
// last one was stopped by a pause request. In that order of precedence:
// training, diverged, finished (step >= total_steps), paused, idle.
TrainingState training_state(const TrainerProgress& progress, bool training, bool paused);

}  // namespace opac
