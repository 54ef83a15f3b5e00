#include "opac/training/trainer_config.hpp"

#include <climits>
#include <stdexcept>

namespace opac {

const SettingTable<TrainerConfig>& TrainerConfig::settings() {
  using C = TrainerConfig;
  static const SettingTable<C> table(
      "trainer config", 6,
      {
          text_setting("task", &C::task, false, "the task's name, recorded in checkpoints and checked on load"),
          integer_setting("total_steps", &C::total_steps, 1, LLONG_MAX, "environment steps of a whole run"),
          integer_setting("random_steps", &C::random_steps, 0, LLONG_MAX, "uniform random actions before learning"),
          integer_setting("updates_per_step", &C::updates_per_step, 1, LLONG_MAX,
                          "gradient updates after each environment step"),
          integer_setting("eval_interval", &C::eval_interval, 0, LLONG_MAX,
                          "steps between evaluations (0: none; the paper's protocol: 5000)"),
          integer_setting("eval_episodes", &C::eval_episodes, 1, LLONG_MAX,
                          "deterministic episodes of one evaluation (the paper's: 20)"),
          integer_setting("value_episodes", &C::value_episodes, 0, LLONG_MAX,
                          "value-bias rollouts at each evaluation, values.csv (0: none)"),
          integer_setting("value_horizon", &C::value_horizon, 1, LLONG_MAX,
                          "truncated rollouts: only states this many steps before the cut count"),
          integer_setting("checkpoint_interval", &C::checkpoint_interval, 0, LLONG_MAX,
                          "steps between periodic checkpoints (0: none)"),
          bool_setting("checkpoint_replay_buffer", &C::checkpoint_replay_buffer,
                       "periodic checkpoints hold the replay buffer (an exact resume)"),
          integer_setting("checkpoint_keep", &C::checkpoint_keep, 1, kMaxCheckpointKeep,
                          "checkpoint generations kept: checkpoint.bin, checkpoint.bin.1, ..."),
          integer_setting("replay_capacity", &C::replay_capacity, 1, LLONG_MAX, "transitions the replay buffer holds"),
          integer_setting("seed", &C::seed, 0, LLONG_MAX, "seed of the environments, random actions and sampling"),
          text_setting("output_dir", &C::output_dir, true,
                       "folder of config.yaml, the CSV logs and checkpoints (\"\": no files)"),
          number_setting("progress_interval_s", &C::progress_interval_s, NumberRange::positive(),
                         "wall seconds between progress lines"),
      });
  return table;
}

void TrainerConfig::validate() const { settings().validate(*this); }

std::string TrainerConfig::to_yaml() const { return settings().to_yaml(*this); }

void TrainerConfig::set(const std::string& key, const std::string& value) { settings().set(*this, key, value); }

}  // namespace opac
