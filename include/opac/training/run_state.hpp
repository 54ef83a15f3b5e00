// The trainer's state as a checkpoint's payload holds it, and its byte form
// (inside the container of io/checkpoint_file.hpp, format version 1), in
// this order:
//   string "opac-trainer", string task, string preset, string the learner
//   configuration as YAML (for people; read, never used), byte array the
//   learner state (BasicLearner::save_state), int64 step, episodes,
//   learning_starts, updates, double last episode return, int32 last episode
//   length, double wall seconds, the generator (io/random_bytes.hpp), uint64 n and
//   n evaluations (int64 step, double mean, std, min, max, wall_s, double
//   array returns, int32 array lengths), uint8 replay flag (0 or 1) and with
//   1 the replay buffer (ReplayBuffer::save). Checkpoints written since task
//   specs put before the replay flag a byte 2, then the spec's hash, file
//   and YAML as strings (one without them loads on the task's name alone).
//   A run under policy checkpoints puts after that a byte 3 and its
//   section: int64 episodes judged, int64 steps owed, double lowest return,
//   uint8 kept flag, double kept score, int64 episodes to judge, int64
//   updates owed, float array the kept policy's parameters (Policy::
//   parameters; empty when none is kept).
// Strings and arrays are a uint64 count and the elements.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "opac/training/evaluation.hpp"
#include "opac/learner/learner_config.hpp"
#include "opac/learner/replay_buffer.hpp"
#include "opac/training/policy_checkpoints.hpp"
#include "opac/util/random.hpp"

namespace opac {

// A run's policy checkpoints (policy_checkpoints.hpp): the rule's counters,
// the updates of the batch not made yet, and the kept policy.
struct PolicyCheckpointRecord {
  PolicyCheckpointRule::State rule;
  int64_t updates_owed = 0;
  std::vector<float> kept;  // Policy::parameters() of the kept policy; empty when none is
};

struct RunState {
  std::string task;
  std::string preset;
  std::string learner_yaml;
  std::vector<uint8_t> learner;  // BasicLearner::save_state()
  int64_t step = 0;
  int64_t episodes = 0;          // finished training episodes
  int64_t learning_starts = 0;   // first step that updates
  int64_t updates = 0;
  double last_episode_return = 0;
  int32_t last_episode_length = 0;
  double wall_s = 0;
  Random rng;                    // the trainer's (random actions)
  std::vector<EvaluationResult> evaluations;
  std::shared_ptr<ReplayBuffer> replay_buffer;  // null: not stored
  std::string spec_hash;  // the task spec's (""  in older checkpoints)
  std::string spec_file;
  std::string spec_text;
  std::optional<PolicyCheckpointRecord> policy_checkpoints;  // a run under them has one
};

std::vector<uint8_t> encode_run_state(const RunState& state);

// Parses a payload. Throws std::runtime_error, saying what is wrong, for a
// payload that is truncated, has trailing bytes, holds a non-finite or
// impossible value (a negative counter, a flag other than 0 or 1, more
// finished episodes than steps, a kept policy without a kept score), or a replay buffer of another shape than
// obs_dim x act_dim x replay_capacity. The learner bytes are not parsed
// here (BasicLearner::load_state checks them).
RunState decode_run_state(const std::vector<uint8_t>& payload, int obs_dim, int act_dim, size_t replay_capacity);

// What a payload holds, for describing a checkpoint without the task it was
// made for: every field of the state but the replay buffer, of which only
// its header (shape and size) is read. Throws std::runtime_error as
// decode_run_state does for what it reads.
struct RunStateSummary {
  RunState state;  // replay_buffer stays null
  bool has_replay_buffer = false;
  int replay_obs_dim = 0;
  int replay_act_dim = 0;
  uint64_t replay_capacity = 0;
  uint64_t replay_size = 0;
};
RunStateSummary summarize_run_state(const std::vector<uint8_t>& payload);

// The learner's configuration from "key: value" lines (a checkpoint's
// learner_yaml, config.yaml's learner section unindented) over `preset`'s.
// Lines written before `precision` named the whole variant (its two bf16
// layers as fields of their own) read as that variant. A key this build does
// not know, or a bad value, throws std::invalid_argument naming it.
LearnerConfig learner_config_from_lines(const std::string& preset, const std::string& lines);

// learner_config_from_lines of a checkpoint's learner_yaml, on one thread.
LearnerConfig checkpoint_learner_config(const RunState& s);

// An empty replay buffer as `learner` samples it: uniform, or by LAP's
// priorities (ReplayBuffer::use_priorities).
std::shared_ptr<ReplayBuffer> make_replay_buffer(int obs_dim, int act_dim, size_t capacity, uint64_t seed,
                                                 const LearnerConfig& learner);

// What tells two learners' runs apart beyond their preset: the parts of
// TD7 each has (representation, replay, target_clip, target_update,
// policy_checkpoints), as "representation sale, replay lap, target_clip
// true, target_update hard, policy_checkpoints false";
// a checkpoint of another is refused naming both.
std::string learner_parts(const LearnerConfig& learner);

}  // namespace opac
