#pragma once
// A small trainer for the core gtests: InvertedPendulum (or another task)
// with 200-step episodes, 32-32 networks, batches of 32, one thread.

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "opac/learner/learner_config.hpp"
#include "opac/training/trainer.hpp"
#include "opac/sim/environment.hpp"
#include "opac/sim/task_registry.hpp"

namespace opac_test {

constexpr int kEpisodeLimit = 200;  // short episodes keep the evaluations cheap

inline opac::TrainerConfig small_config(uint64_t seed = 7) {
  opac::TrainerConfig c;
  c.total_steps = 600;
  c.random_steps = 100;
  c.updates_per_step = 1;
  c.eval_interval = 200;
  c.eval_episodes = 3;
  c.checkpoint_interval = 0;
  c.replay_capacity = 5000;
  c.seed = seed;
  c.progress_interval_s = 1e9;  // only the forced report at the end of train()
  return c;
}

inline opac::LearnerConfig small_learner(const std::string& task = "inverted_pendulum",
                                         const std::string& preset = "opac_mean", std::vector<int> hidden = {32, 32}) {
  auto env = opac::make_task(task, "", kEpisodeLimit);
  opac::LearnerConfig c = opac::LearnerConfig::preset_config(preset, env->info().obs_dim, env->info().act_dim);
  c.hidden = std::move(hidden);
  c.batch_size = 32;
  c.threads = 1;
  return c;
}

// Two environments and a trainer on them; the environments outlive the
// trainer (members are destroyed in reverse order).
struct Rig {
  std::unique_ptr<opac::Environment> train_env;
  std::unique_ptr<opac::Environment> eval_env;
  std::unique_ptr<opac::Trainer> trainer;

  Rig(const opac::TrainerConfig& config, const opac::LearnerConfig& learner,
      const std::string& task = "inverted_pendulum")
      : Rig(config, learner, opac::make_task(task, "", kEpisodeLimit), opac::make_task(task, "", kEpisodeLimit)) {}
  Rig(const opac::TrainerConfig& config, const opac::LearnerConfig& learner, std::unique_ptr<opac::Environment> train,
      std::unique_ptr<opac::Environment> eval)
      : train_env(std::move(train)), eval_env(std::move(eval)) {
    trainer = std::make_unique<opac::Trainer>(config, learner, *train_env, *eval_env);
  }
  opac::Trainer& operator*() { return *trainer; }
  opac::Trainer* operator->() { return trainer.get(); }
};

}  // namespace opac_test
