#include "opac/training/checkpoint_description.hpp"

#include <cstdio>
#include <sstream>
#include <stdexcept>

#include "opac/io/checkpoint_file.hpp"
#include "opac/training/run_state.hpp"
#include "opac/util/settings.hpp"

namespace opac {
namespace {

std::string json_number(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  return buf;
}

// The learner's "key: value" lines as a JSON object of strings.
std::string json_settings(const std::string& yaml) {
  std::string out;
  for (const auto& [key, value] : read_setting_lines(yaml)) {
    out += (out.empty() ? "" : ", ") + json_quote(key) + ": " + json_quote(value);
  }
  return "{" + out + "}";
}

}  // namespace

std::string describe_checkpoint_json(const std::string& path) {
  const std::vector<uint8_t> payload = read_checkpoint_file(path);
  RunStateSummary summary;
  try {
    summary = summarize_run_state(payload);
  } catch (const std::exception& e) {
    throw std::runtime_error("checkpoint " + path + " is not a trainer checkpoint: " + e.what());
  }
  const RunState& s = summary.state;
  std::ostringstream o;
  o << "{\"file\": " << json_quote(path) << ", \"format_version\": " << kCheckpointVersion
    << ", \"payload_bytes\": " << payload.size() << ",\n";
  o << " \"task\": " << json_quote(s.task) << ", \"preset\": " << json_quote(s.preset) << ",\n";
  o << " \"task_spec\": {\"hash\": " << json_quote(s.spec_hash) << ", \"file\": " << json_quote(s.spec_file)
    << "},\n";
  o << " \"step\": " << s.step << ", \"episodes\": " << s.episodes << ", \"learning_starts\": " << s.learning_starts
    << ", \"updates\": " << s.updates << ",\n";
  o << " \"last_episode_return\": " << json_number(s.last_episode_return)
    << ", \"last_episode_length\": " << s.last_episode_length << ", \"wall_s\": " << json_number(s.wall_s) << ",\n";
  o << " \"learner\": " << json_settings(s.learner_yaml) << ",\n";
  o << " \"learner_state_bytes\": " << s.learner.size() << ",\n";
  o << " \"evaluations\": [";
  for (size_t i = 0; i < s.evaluations.size(); ++i) {
    const auto& e = s.evaluations[i];
    o << (i ? ",\n   " : "\n   ") << "{\"step\": " << e.step << ", \"mean\": " << json_number(e.mean)
      << ", \"std\": " << json_number(e.std) << ", \"min\": " << json_number(e.min)
      << ", \"max\": " << json_number(e.max) << ", \"wall_s\": " << json_number(e.wall_s)
      << ", \"episodes\": " << e.returns.size() << "}";
  }
  o << "],\n";
  o << " \"policy_checkpoints\": ";
  if (s.policy_checkpoints) {
    const PolicyCheckpointRecord& r = *s.policy_checkpoints;
    o << "{\"episodes_judged\": " << r.rule.episodes_judged << ", \"steps_owed\": " << r.rule.steps_owed
      << ", \"episodes_to_judge\": " << r.rule.episodes_to_judge << ", \"updates_owed\": " << r.updates_owed
      << ", \"kept\": " << (r.rule.has_kept ? "true" : "false");
    if (r.rule.has_kept) o << ", \"kept_score\": " << json_number(r.rule.kept_score);
    o << ", \"kept_parameters\": " << r.kept.size() << "},\n";
  } else {
    o << "null,\n";
  }
  o << " \"replay_buffer\": ";
  if (summary.has_replay_buffer) {
    o << "{\"obs_dim\": " << summary.replay_obs_dim << ", \"act_dim\": " << summary.replay_act_dim
      << ", \"capacity\": " << summary.replay_capacity << ", \"size\": " << summary.replay_size << "}";
  } else {
    o << "null";
  }
  o << "}\n";
  return o.str();
}

}  // namespace opac
