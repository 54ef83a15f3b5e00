// What a run trains with unless it is told otherwise: the one place the
// agent node (and so every launch file) and the headless trainer opac_train
// both start from, so that the two can never train different things. The
// learner's settings belong to its preset (LearnerConfig::preset_config);
// config/algorithms.yaml and --set only override them.
#pragma once

#include <cstdint>
#include <string>

#include "opac/learner/learner_config.hpp"
#include "opac/training/trainer_config.hpp"
#include "opac/sim/environment.hpp"

namespace opac {

// Threads of one update in a run: a training run alone uses both cores of
// the machine it was measured on.
constexpr int kRunLearnerThreads = 2;
// Steps between the periodic checkpoints of a run.
constexpr int64_t kRunCheckpointInterval = 50000;

// The paper's training budget of a task (Hopper and InvertedPendulum 1M,
// Ant, HalfCheetah and Walker2d 3M, Humanoid 10M); 1M for another task.
int64_t paper_budget(const std::string& task);

// The preset's settings with kRunLearnerThreads and use_run_precision.
LearnerConfig run_learner_config(const std::string& preset, int obs_dim, int act_dim);
// A run's precision: on a CPU that runs bf16 (AVX512-BF16, see
// bf16::support()), bf16 with every network's first layer and the critics'
// output layer in fp32; fp32 elsewhere. That bf16 passed the rule fixed
// before its runs (results/precision.md): over the five paper seeds of
// Walker2d at opac_mean's setting, an IQM of at least 90% of fp32's with
// overlapping intervals, where plain bf16 did not. The two layers are kept
// in fp32: the variant bf16_fp32_edges (`--set precision=bf16` is plain
// bf16). The presets themselves (LearnerConfig) stay fp32.
void use_run_precision(LearnerConfig& config);
// For a run that resumes a checkpoint without being told a precision: the
// whole precision variant the checkpoint's learner was trained with
// (precision, the layers kept in fp32, bf16_fp32_actor_gradient), so that
// a resumed run goes on as it began; fp32 when this CPU cannot run bf16.
// `config` is left as it is when the file does not read (the trainer's
// loader then says why, and tries the older generations).
void resume_precision(const std::string& checkpoint, LearnerConfig& config);
// TrainerConfig's defaults with the task, its paper budget and
// kRunCheckpointInterval.
TrainerConfig run_trainer_config(const std::string& task);

// The learner configuration a Trainer runs: `learner` with the task's sizes
// and the run's seed (the trainer's). Throws std::invalid_argument when
// `learner` names other sizes than the task's.
LearnerConfig fit_learner_config(LearnerConfig learner, const EnvironmentInfo& task, const TrainerConfig& trainer);

// The "trainer:" and "learner:" sections of a run's config.yaml, each
// setting on a line of its own indented by two spaces.
std::string run_config_yaml(const TrainerConfig& trainer, const LearnerConfig& learner);
// The same as one JSON object, {"trainer": {...}, "learner": {...}}, every
// value typed (numbers, booleans, lists; text and named choices as strings).
std::string run_config_json(const TrainerConfig& trainer, const LearnerConfig& learner);

}  // namespace opac
