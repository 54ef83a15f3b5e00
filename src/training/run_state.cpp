#include "opac/io/random_bytes.hpp"
#include "opac/training/run_state.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <stdexcept>

#include "opac/io/byte_stream.hpp"
#include "opac/util/finite.hpp"
#include "opac/util/printable.hpp"
#include "opac/util/settings.hpp"

namespace opac {
namespace {

constexpr char kSectionName[] = "opac-trainer";
// In place of the replay flag: the task spec's section comes first.
constexpr uint8_t kSpecFollows = 2;
// Then, for a run under policy checkpoints, their section.
constexpr uint8_t kPolicyCheckpointsFollow = 3;

void put_policy_checkpoints(ByteWriter& out, const PolicyCheckpointRecord& r) {
  out.put(r.rule.episodes_judged);
  out.put(r.rule.steps_owed);
  out.put(r.rule.lowest_return);
  out.put<uint8_t>(r.rule.has_kept ? 1 : 0);
  out.put(r.rule.kept_score);
  out.put(r.rule.episodes_to_judge);
  out.put(r.updates_owed);
  out.put_array(r.kept.data(), r.kept.size());
}

PolicyCheckpointRecord get_policy_checkpoints(ByteReader& in) {
  PolicyCheckpointRecord r;
  r.rule.episodes_judged = in.get<int64_t>();
  r.rule.steps_owed = in.get<int64_t>();
  r.rule.lowest_return = in.get<double>();
  const auto kept_flag = in.get<uint8_t>();
  r.rule.kept_score = in.get<double>();
  r.rule.episodes_to_judge = in.get<int64_t>();
  r.updates_owed = in.get<int64_t>();
  const auto n = in.get<uint64_t>();
  if (n > in.remaining() / sizeof(float)) throw std::runtime_error("its kept policy is truncated");
  r.kept.resize(n);
  in.get_bytes(r.kept.data(), n * sizeof(float));
  if (kept_flag > 1) throw std::runtime_error("its policy checkpoints' kept flag is neither 0 nor 1");
  r.rule.has_kept = kept_flag == 1;
  if (r.rule.has_kept == r.kept.empty()) {
    throw std::runtime_error(r.rule.has_kept ? "it has kept a policy and holds none"
                                             : "it holds a kept policy but has kept none");
  }
  if (r.updates_owed < 0) throw std::runtime_error("its policy checkpoints owe a negative number of updates");
  require_finite(r.kept.data(), r.kept.size(), "its kept policy");
  const double scores[] = {r.rule.lowest_return, r.rule.kept_score};
  require_finite(scores, 2, "its policy checkpoints' scores");
  return r;
}

void put_evaluation(ByteWriter& out, const EvaluationResult& e) {
  out.put(e.step);
  out.put(e.mean);
  out.put(e.std);
  out.put(e.min);
  out.put(e.max);
  out.put(e.wall_s);
  out.put_array(e.returns.data(), e.returns.size());
  out.put_array(e.lengths.data(), e.lengths.size());
}

EvaluationResult get_evaluation(ByteReader& in) {
  EvaluationResult e;
  e.step = in.get<int64_t>();
  e.mean = in.get<double>();
  e.std = in.get<double>();
  e.min = in.get<double>();
  e.max = in.get<double>();
  e.wall_s = in.get<double>();
  const auto n = in.get<uint64_t>();
  if (n > in.remaining() / sizeof(double)) throw std::runtime_error("its evaluation record is truncated");
  e.returns.resize(n);
  in.get_bytes(e.returns.data(), n * sizeof(double));
  const auto m = in.get<uint64_t>();
  if (m > in.remaining() / sizeof(int)) throw std::runtime_error("its evaluation record is truncated");
  e.lengths.resize(m);
  in.get_bytes(e.lengths.data(), m * sizeof(int));
  const std::string where = "its evaluation record at step " + std::to_string(e.step);
  const double figures[] = {e.mean, e.std, e.min, e.max, e.wall_s};
  require_finite(figures, 5, where);
  require_finite(e.returns.data(), e.returns.size(), where + " (returns)");
  if (e.step < 0 || e.returns.size() != e.lengths.size() ||
      std::any_of(e.lengths.begin(), e.lengths.end(), [](int length) { return length < 1; })) {
    throw std::runtime_error(where + " is inconsistent");
  }
  return e;
}

}  // namespace

std::vector<uint8_t> encode_run_state(const RunState& s) {
  ByteWriter out;
  out.put_string(kSectionName);
  out.put_string(s.task);
  out.put_string(s.preset);
  out.put_string(s.learner_yaml);
  out.put_array(s.learner.data(), s.learner.size());
  out.put(s.step);
  out.put(s.episodes);
  out.put(s.learning_starts);
  out.put(s.updates);
  out.put(s.last_episode_return);
  out.put<int32_t>(s.last_episode_length);
  out.put(s.wall_s);
  write_random(out, s.rng);
  out.put<uint64_t>(s.evaluations.size());
  for (const auto& e : s.evaluations) put_evaluation(out, e);
  if (!s.spec_hash.empty()) {
    out.put<uint8_t>(kSpecFollows);
    out.put_string(s.spec_hash);
    out.put_string(s.spec_file);
    out.put_string(s.spec_text);
  }
  if (s.policy_checkpoints) {
    out.put<uint8_t>(kPolicyCheckpointsFollow);
    put_policy_checkpoints(out, *s.policy_checkpoints);
  }
  out.put<uint8_t>(s.replay_buffer ? 1 : 0);
  if (s.replay_buffer) s.replay_buffer->save(out);
  return out.take();
}

namespace {

// The fields before the replay buffer flag.
void decode_until_replay(ByteReader& in, RunState& s) {
  if (in.get_string(64) != kSectionName) throw std::runtime_error("it holds no trainer state");
  s.task = in.get_string(kMaxNameBytes);
  s.preset = in.get_string(kMaxNameBytes);
  s.learner_yaml = in.get_string();
  const auto learner_size = in.get<uint64_t>();
  if (learner_size > in.remaining()) throw std::runtime_error("the learner state is truncated");
  s.learner.resize(learner_size);
  in.get_bytes(s.learner.data(), learner_size);
  s.step = in.get<int64_t>();
  s.episodes = in.get<int64_t>();
  s.learning_starts = in.get<int64_t>();
  s.updates = in.get<int64_t>();
  s.last_episode_return = in.get<double>();
  s.last_episode_length = in.get<int32_t>();
  s.wall_s = in.get<double>();
  read_random(in, s.rng);
  const auto n_evals = in.get<uint64_t>();
  if (n_evals > in.remaining()) throw std::runtime_error("the evaluation history is truncated");
  for (uint64_t i = 0; i < n_evals; ++i) s.evaluations.push_back(get_evaluation(in));
}

// The task spec's section and the policy checkpoints', where the payload
// has them, and the replay flag.
uint8_t decode_spec_and_replay_flag(ByteReader& in, RunState& s) {
  uint8_t flag = in.get<uint8_t>();
  if (flag == kSpecFollows) {
    s.spec_hash = in.get_string(64);
    s.spec_file = in.get_string(4096);
    s.spec_text = in.get_string(1 << 20);
    flag = in.get<uint8_t>();
  }
  if (flag == kPolicyCheckpointsFollow) {
    s.policy_checkpoints = get_policy_checkpoints(in);
    flag = in.get<uint8_t>();
  }
  if (flag > 1) throw std::runtime_error("its replay buffer flag is neither 0 nor 1");
  return flag;
}

void check_counters(const RunState& s) {
  if (s.step < 0 || s.episodes < 0 || s.episodes > s.step || s.learning_starts < 0 || s.updates < 0 ||
      s.last_episode_length < 0 || !std::isfinite(s.last_episode_return) || !std::isfinite(s.wall_s) || s.wall_s < 0) {
    throw std::runtime_error("its counters are invalid");
  }
}

}  // namespace

RunState decode_run_state(const std::vector<uint8_t>& payload, int obs_dim, int act_dim, size_t replay_capacity) {
  ByteReader in(payload);
  RunState s;
  decode_until_replay(in, s);
  const auto buffer_flag = decode_spec_and_replay_flag(in, s);
  if (buffer_flag == 1) {
    // As the checkpoint's learner sampled it (a LAP buffer holds its priorities).
    s.replay_buffer = make_replay_buffer(obs_dim, act_dim, replay_capacity, 0, checkpoint_learner_config(s));
    s.replay_buffer->load(in);
  }
  if (in.remaining() != 0) throw std::runtime_error("it has trailing bytes");
  check_counters(s);
  if (s.replay_buffer && s.replay_buffer->size() > static_cast<uint64_t>(s.step)) {
    throw std::runtime_error("its replay buffer holds more transitions than steps were taken");
  }
  return s;
}

RunStateSummary summarize_run_state(const std::vector<uint8_t>& payload) {
  ByteReader in(payload);
  RunStateSummary out;
  decode_until_replay(in, out.state);
  check_counters(out.state);
  const auto buffer_flag = decode_spec_and_replay_flag(in, out.state);
  out.has_replay_buffer = buffer_flag == 1;
  if (out.has_replay_buffer) {
    // The buffer's own header (ReplayBuffer::save): obs_dim, act_dim,
    // capacity, size; its data is not read.
    out.replay_obs_dim = in.get<int32_t>();
    out.replay_act_dim = in.get<int32_t>();
    out.replay_capacity = in.get<uint64_t>();
    out.replay_size = in.get<uint64_t>();
  }
  return out;
}

LearnerConfig learner_config_from_lines(const std::string& preset, const std::string& text) {
  const std::vector<std::pair<std::string, std::string>> fields = read_setting_lines(text);
  int obs_dim = 0, act_dim = 0;
  for (const auto& [k, v] : fields) {
    if (k != "obs_dim" && k != "act_dim") continue;
    long long dim = 0;
    try {
      dim = parse_setting_integer(v);
    } catch (const SettingParseError& e) {
      throw std::invalid_argument("learner config: " + k + " = '" + printable(v) + "' is not " + e.what());
    }
    if (dim < 0 || dim > INT32_MAX) {
      throw std::invalid_argument("learner config: " + k + " = '" + printable(v) + "' is out of range");
    }
    (k == "obs_dim" ? obs_dim : act_dim) = static_cast<int>(dim);
  }
  LearnerConfig c = LearnerConfig::preset_config(preset, obs_dim, act_dim);
  for (const auto& [k, v] : fields) {
    if (k == "preset" || k == "obs_dim" || k == "act_dim") continue;
    // Checkpoints written before `precision` named the whole variant give
    // its two layers as settings of their own, after it.
    if (k == "bf16_fp32_first_layer") {
      c.bf16_fp32_first_layer = parse_setting_bool(v);
    } else if (k == "bf16_fp32_critic_output") {
      c.bf16_fp32_critic_output = parse_setting_bool(v);
    } else {
      c.set(k, v);
    }
  }
  return c;
}

LearnerConfig checkpoint_learner_config(const RunState& s) {
  LearnerConfig c = learner_config_from_lines(s.preset, s.learner_yaml);
  c.threads = 1;
  return c;
}

std::shared_ptr<ReplayBuffer> make_replay_buffer(int obs_dim, int act_dim, size_t capacity, uint64_t seed,
                                                 const LearnerConfig& learner) {
  auto buffer = std::make_shared<ReplayBuffer>(obs_dim, act_dim, capacity, seed);
  if (learner.replay == ReplayKind::kLap) buffer->use_priorities(learner.lap_alpha, learner.lap_min_priority);
  return buffer;
}

std::string learner_parts(const LearnerConfig& learner) {
  const auto& table = LearnerConfig::settings();
  std::string out;
  for (const char* key : {"representation", "replay", "target_clip", "target_update", "policy_checkpoints"}) {
    out += (out.empty() ? "" : ", ") + std::string(key) + " " + table.text(learner, key);
  }
  return out;
}

}  // namespace opac
