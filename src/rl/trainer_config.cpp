#include "opac/rl/trainer_config.hpp"

#include <climits>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace opac {
namespace {

void require(bool ok, const std::string& field, const std::string& why) {
  if (!ok) throw std::invalid_argument("trainer config: " + field + " " + why);
}

}  // namespace

void TrainerConfig::validate() const {
  require(total_steps > 0, "total_steps", "must be positive, got " + std::to_string(total_steps));
  require(random_steps >= 0, "random_steps", "must be >= 0");
  require(updates_per_step >= 1, "updates_per_step", "must be at least 1");
  require(eval_interval >= 0, "eval_interval", "must be >= 0 (0 = never)");
  require(eval_episodes >= 1, "eval_episodes", "must be at least 1, got " + std::to_string(eval_episodes));
  require(value_episodes >= 0, "value_episodes", "must be >= 0 (0 = no value diagnostics)");
  require(value_horizon >= 1, "value_horizon", "must be at least 1");
  require(checkpoint_interval >= 0, "checkpoint_interval", "must be >= 0 (0 = never)");
  require(checkpoint_keep >= 1 && checkpoint_keep <= kMaxCheckpointKeep, "checkpoint_keep",
          "must be in [1, " + std::to_string(kMaxCheckpointKeep) + "], got " + std::to_string(checkpoint_keep));
  require(replay_capacity > 0, "replay_capacity", "must be positive");
  require(std::isfinite(progress_interval_s) && progress_interval_s > 0, "progress_interval_s", "must be positive");
}

std::string TrainerConfig::to_yaml() const {
  std::ostringstream o;
  o << "task: " << task << "\n";
  o << "total_steps: " << total_steps << "\n";
  o << "random_steps: " << random_steps << "\n";
  o << "updates_per_step: " << updates_per_step << "\n";
  o << "eval_interval: " << eval_interval << "\n";
  o << "eval_episodes: " << eval_episodes << "\n";
  o << "value_episodes: " << value_episodes << "\n";
  o << "value_horizon: " << value_horizon << "\n";
  o << "checkpoint_interval: " << checkpoint_interval << "\n";
  o << "checkpoint_replay_buffer: " << (checkpoint_replay_buffer ? "true" : "false") << "\n";
  o << "checkpoint_keep: " << checkpoint_keep << "\n";
  o << "replay_capacity: " << replay_capacity << "\n";
  o << "seed: " << seed << "\n";
  o << "output_dir: \"" << output_dir << "\"\n";
  o << "progress_interval_s: " << progress_interval_s << "\n";
  return o.str();
}

void TrainerConfig::set(const std::string& key, const std::string& value) {
  auto integer = [&](long long lo, long long hi = LLONG_MAX) {
    size_t used = 0;
    long long x = 0;
    try {
      x = std::stoll(value, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != value.size() || x < lo || x > hi) {
      throw std::invalid_argument("trainer config: " + key + " = '" + value + "' is not an integer in [" +
                                  std::to_string(lo) + ", " + std::to_string(hi) + "]");
    }
    return x;
  };
  if (key == "task") {
    task = value;
  } else if (key == "total_steps") {
    total_steps = integer(1);
  } else if (key == "random_steps") {
    random_steps = integer(0);
  } else if (key == "updates_per_step") {
    updates_per_step = static_cast<int>(integer(1, INT_MAX));
  } else if (key == "eval_interval") {
    eval_interval = integer(0);
  } else if (key == "eval_episodes") {
    eval_episodes = static_cast<int>(integer(1, INT_MAX));
  } else if (key == "value_episodes") {
    value_episodes = static_cast<int>(integer(0, INT_MAX));
  } else if (key == "value_horizon") {
    value_horizon = static_cast<int>(integer(1, INT_MAX));
  } else if (key == "checkpoint_interval") {
    checkpoint_interval = integer(0);
  } else if (key == "checkpoint_replay_buffer") {
    if (value != "true" && value != "false") throw std::invalid_argument("trainer config: " + key + " must be true or false");
    checkpoint_replay_buffer = value == "true";
  } else if (key == "checkpoint_keep") {
    checkpoint_keep = static_cast<int>(integer(1, kMaxCheckpointKeep));
  } else if (key == "replay_capacity") {
    replay_capacity = static_cast<size_t>(integer(1));
  } else if (key == "seed") {
    seed = static_cast<uint64_t>(integer(0));
  } else if (key == "output_dir") {
    // to_yaml writes the folder in quotes.
    output_dir = value.size() >= 2 && value.front() == '"' && value.back() == '"' ? value.substr(1, value.size() - 2)
                                                                                  : value;
  } else if (key == "progress_interval_s") {
    size_t used = 0;
    double x = 0;
    try {
      x = std::stod(value, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != value.size() || !(x > 0)) {
      throw std::invalid_argument("trainer config: progress_interval_s = '" + value + "' is not a positive number");
    }
    progress_interval_s = x;
  } else {
    throw std::invalid_argument("trainer config: unknown field '" + key + "'");
  }
}

}  // namespace opac
