// The trainer's configuration: every field of a run that is not a learner
// field, with its text form (config.yaml, ROS parameters, --set).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "opac/learner/replay_buffer.hpp"
#include "opac/util/settings.hpp"

namespace opac {

struct TrainerConfig {
  static constexpr int kMaxCheckpointKeep = 1000;

  std::string task;                   // recorded in checkpoints, checked on load
  int64_t total_steps = 1000000;      // environment steps of a whole run
  int64_t random_steps = 10000;       // uniform random actions before learning
  int updates_per_step = 1;
  int64_t eval_interval = 5000;       // 0: no periodic evaluation
  int eval_episodes = 20;
  int value_episodes = 5;             // value-bias rollouts per periodic evaluation (0: none)
  int value_horizon = 300;            // truncated episodes: states this far before the cut
  int64_t checkpoint_interval = 0;    // 0: no periodic checkpoints
  bool checkpoint_replay_buffer = false;
  int checkpoint_keep = 3;            // checkpoint generations kept: path, path.1, ... path.<keep-1>
  size_t replay_capacity = ReplayBuffer::kDefaultCapacity;
  uint64_t seed = 0;                  // environment seeds, random actions, replay sampling
  std::string output_dir;             // "": write no files
  double progress_interval_s = 5.0;   // wall seconds between progress callbacks

  // Throws std::invalid_argument naming the first bad field.
  void validate() const;
  std::string to_yaml() const;
  // Sets a field from its text form; throws std::invalid_argument on an
  // unknown key or a bad value.
  void set(const std::string& key, const std::string& value);

  // The one description of every field (name, member, parser, range,
  // help): set, validate, to_yaml and the docs' table all read it.
  static const SettingTable<TrainerConfig>& settings();
};

}  // namespace opac
