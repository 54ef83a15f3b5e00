// The trainer's checkpoint store (Trainer, trainer.hpp): the run's state
// written atomically to checkpoint.bin and its older generations, best.bin
// after the best evaluation so far, and loading them back.
#include <filesystem>
#include <stdexcept>

#include "opac/io/checkpoint_file.hpp"
#include "opac/io/checkpoint_generations.hpp"
#include "opac/training/run_state.hpp"
#include "opac/training/trainer.hpp"
#include "opac/util/printable.hpp"
#include "trainer_detail.hpp"

namespace opac {

using namespace trainer_detail;

void Trainer::keep_if_best(const EvaluationResult& result) {
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    if (config_.output_dir.empty() || best_of(evaluations_) != &evaluations_.back() ||
        evaluations_.back().step != result.step) {
      return;
    }
  }
  std::string error;
  int64_t at = -1;
  try {
    at = write_checkpoint(best_checkpoint_path(), false, 1);
  } catch (const std::exception& e) {
    error = e.what();
  }
  std::lock_guard<std::mutex> lock(state_mutex_);
  best_checkpoint_error_ = error;
  if (error.empty()) best_checkpoint_step_ = at;
}

void Trainer::periodic_checkpoint() {
  try {
    save_run_checkpoint();
  } catch (const std::exception&) {
    // Recorded in progress() and told to the checkpoint callback; the next
    // interval tries again. A diverged state is not saved, and training
    // ends on it in train().
  }
}

void Trainer::save_run_checkpoint() {
  const std::string path = default_checkpoint_path();
  int64_t at;
  std::function<void(const CheckpointReport&)> callback;
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    at = step_;
    callback = checkpoint_callback_;
  }
  CheckpointReport report{at, path, ""};
  try {
    if (!config_.output_dir.empty()) std::filesystem::create_directories(config_.output_dir);
    report.step = at = write_checkpoint(path, config_.checkpoint_replay_buffer);
  } catch (const std::exception& e) {
    report.error = e.what();
  }
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    last_checkpoint_error_ = report.error;
    if (report.error.empty()) last_checkpoint_step_ = at;
  }
  if (callback) callback(report);
  if (!report.error.empty()) throw std::runtime_error(report.error);
}

void Trainer::set_checkpoint_callback(std::function<void(const CheckpointReport&)> callback) {
  std::lock_guard<std::mutex> lock(state_mutex_);
  checkpoint_callback_ = std::move(callback);
}

std::string Trainer::default_checkpoint_path() const {
  return (config_.output_dir.empty() ? std::string(".") : config_.output_dir) + "/checkpoint.bin";
}

std::string Trainer::best_checkpoint_path() const {
  return (config_.output_dir.empty() ? std::string(".") : config_.output_dir) + "/best.bin";
}

RunState Trainer::run_state(bool include_replay_buffer) const {
  std::lock_guard<std::mutex> lock(state_mutex_);
  return run_state_locked(include_replay_buffer);
}

RunState Trainer::run_state_locked(bool include_replay_buffer) const {
  RunState s;
  s.task = config_.task;
  s.spec_hash = spec_hash_;
  s.spec_file = spec_file_;
  s.spec_text = spec_text_;
  s.preset = learner_.config().preset;
  s.learner_yaml = learner_.config().to_yaml();
  s.learner = learner_.save_state();
  s.step = step_;
  s.episodes = episodes_;
  s.learning_starts = learning_starts_;
  s.updates = updates_;
  s.last_episode_return = last_episode_return_;
  s.last_episode_length = last_episode_length_;
  s.wall_s = wall_seconds();
  s.rng = rng_;
  s.evaluations = evaluations_;
  if (checkpoint_rule_) {
    s.policy_checkpoints = PolicyCheckpointRecord{checkpoint_rule_->state(), updates_owed_,
                                                  kept_policy_ ? kept_policy_->parameters() : std::vector<float>()};
  }
  if (include_replay_buffer) s.replay_buffer = buffer_;
  return s;
}

void Trainer::save_checkpoint(const std::string& path, bool include_replay_buffer) {
  write_checkpoint(path, include_replay_buffer);
}

int64_t Trainer::write_checkpoint(const std::string& path, bool include_replay_buffer, int keep) {
  std::vector<uint8_t> bytes;
  int64_t at;
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    if (!diverged_) {
      // The state load_checkpoint would refuse is never written.
      const std::string part = learner_.non_finite_part();
      if (!part.empty()) mark_diverged(part + ": it holds a non-finite value");
    }
    if (diverged_) {
      throw std::logic_error("cannot save a checkpoint of a diverged state (" + divergence_ +
                             "); the last good checkpoint is kept");
    }
    bytes = encode_run_state(run_state_locked(include_replay_buffer));
    at = step_;
  }
  write_checkpoint_file(path.empty() ? default_checkpoint_path() : path, bytes, keep > 0 ? keep : config_.checkpoint_keep);
  return at;
}

CheckpointChoice Trainer::load_latest_checkpoint(const std::string& path) {
  const std::vector<std::string> candidates = existing_generations(path);
  if (candidates.empty()) throw std::runtime_error("no checkpoint at '" + path + "' (nor older generations of it)");
  CheckpointChoice choice;
  for (const std::string& candidate : candidates) {
    try {
      choice.note = load_checkpoint(candidate);
      choice.path = candidate;
      return choice;
    } catch (const std::runtime_error& e) {
      choice.refused.push_back(e.what());
    }
  }
  std::string message = "no generation of checkpoint '" + path + "' loads:";
  for (const std::string& why : choice.refused) message += "\n  " + why;
  throw std::runtime_error(message);
}

std::string Trainer::load_checkpoint(const std::string& path) {
  if (training_.load()) throw std::logic_error("cannot load a checkpoint while training; stop training first");
  RunState s;
  LearnerState<float> learner_state;
  std::optional<PolicyCheckpointRule> rule;
  std::optional<Policy> kept;
  try {
    s = decode_run_state(read_checkpoint_file(path), buffer_->obs_dim(), buffer_->act_dim(), config_.replay_capacity);
    if (s.task != config_.task) {
      throw std::runtime_error("it is for task " + printable(s.task) + ", this trainer runs task " + config_.task);
    }
    if (!s.spec_hash.empty() && !spec_hash_.empty() && s.spec_hash != spec_hash_) {
      throw std::runtime_error("it was trained on another spec of task " + config_.task + " (spec hash " +
                               printable(s.spec_hash) + ", from " + printable(s.spec_file) + "); this trainer's spec " +
                               spec_file_ + " has hash " + spec_hash_ + ": the task's terms differ");
    }
    if (s.preset != learner_.config().preset) {
      throw std::runtime_error("it is for preset " + printable(s.preset) + ", this trainer runs preset " +
                               learner_.config().preset);
    }
    const std::string theirs = learner_parts(checkpoint_learner_config(s)), ours = learner_parts(learner_.config());
    if (theirs != ours) {
      throw std::runtime_error("it is of a learner with " + theirs + "; this trainer's has " + ours);
    }
    // Read and check the learner's state before touching anything.
    learner_state = learner_.read_state(s.learner);
    if (checkpoint_rule_) {
      if (!s.policy_checkpoints) throw std::runtime_error("it holds no state of the policy checkpoints");
      rule = *checkpoint_rule_;
      rule->set_state(s.policy_checkpoints->rule);
      if (!s.policy_checkpoints->kept.empty()) {
        kept = learner_.policy_snapshot();  // the shape; the parameters are the kept policy's
        kept->set_parameters(s.policy_checkpoints->kept);
      }
    } else if (s.policy_checkpoints) {
      throw std::runtime_error("it holds the state of policy checkpoints, which this trainer's learner does not use");
    }
  } catch (const std::exception& e) {
    throw std::runtime_error("cannot load checkpoint '" + path + "': " + e.what());
  }

  // Everything checked: commit.
  std::lock_guard<std::mutex> lock(state_mutex_);
  if (training_.load()) throw std::logic_error("cannot load a checkpoint while training; stop training first");
  learner_.adopt_state(std::move(learner_state));
  const bool has_buffer = s.replay_buffer != nullptr;
  buffer_ = has_buffer ? std::move(s.replay_buffer)
                       : make_replay_buffer(buffer_->obs_dim(), buffer_->act_dim(), config_.replay_capacity,
                                            mix(config_.seed, kReplayBufferTag), learner_.config());
  step_ = s.step;
  episodes_ = s.episodes;
  learning_starts_ = has_buffer ? s.learning_starts : s.step + config_.random_steps;
  updates_ = s.updates;
  last_episode_return_ = s.last_episode_return;
  last_episode_length_ = s.last_episode_length;
  wall_offset_s_ = s.wall_s;
  session_start_ = std::chrono::steady_clock::now();
  rng_ = s.rng;
  evaluations_ = std::move(s.evaluations);
  value_rows_.clear();
  episode_open_ = false;
  if (rule) {
    // Without the buffer, the updates owed cannot be made: the run refills
    // it first, and begins a new judgement.
    PolicyCheckpointRule::State state = rule->state();
    if (!has_buffer) state.episodes_judged = state.steps_owed = 0;
    rule->set_state(state);
    checkpoint_rule_ = std::move(rule);
    updates_owed_ = has_buffer ? s.policy_checkpoints->updates_owed : 0;
    kept_policy_ = std::move(kept);
  }
  diverged_ = false;
  divergence_.clear();
  return learner_.load_note().empty() ? std::string() : "checkpoint '" + path + "': " + learner_.load_note();
}

}  // namespace opac
