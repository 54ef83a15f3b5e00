#include "opac/ros/settings_docs.hpp"

#include <stdexcept>
#include <utility>

#include "opac/learner/learner_config.hpp"
#include "opac/ros/agent_node_config.hpp"
#include "opac/ros/mujoco_sim_node.hpp"
#include "opac/ros/policy_node_config.hpp"
#include "opac/training/trainer_config.hpp"

namespace opac {

const std::vector<SettingsDoc>& settings_docs() {
  static const std::vector<SettingsDoc> docs = {
      {"learner", "docs/trainer.md"}, {"trainer", "docs/trainer.md"}, {"sim", "docs/ros_api.md"},
      {"agent", "docs/ros_api.md"}, {"policy", "docs/ros_api.md"}};
  return docs;
}

std::string settings_markdown(const std::string& name) {
  if (name == "learner") {
    // Each preset's values, for Walker2d's sizes (17 observations, 6 actions).
    std::vector<std::pair<std::string, LearnerConfig>> presets;
    std::string changes;
    for (const auto& p : LearnerConfig::preset_names()) {
      presets.emplace_back(p, LearnerConfig::preset_config(p, 17, 6));
      std::string list;
      for (const auto& [key, value] : LearnerConfig::preset_changes(p)) list += (list.empty() ? "" : ", ") + key + "=" + value;
      changes += "- `" + p + "`: " + (list.empty() ? std::string("the base as it is") : "`" + list + "`") + "\n";
    }
    return "Each preset is the base, `LearnerConfig`'s defaults (the SAC paper's learner), with a few changes "
           "(`learner_config.cpp`'s one table of presets), and `target_entropy` -act_dim:\n\n" +
           changes +
           "\nEach preset's value of every field (for Walker2d: `target_entropy` is -act_dim). A run (`opac_train`, "
           "the agent) starts from these and changes two things (`run_defaults.hpp`; `--print-config` shows a run's "
           "settings): `threads` 2, and on a CPU with AVX512-BF16 `precision` bf16_fp32_edges.\n\n" +
           settings_markdown(LearnerConfig::settings(), presets);
  }
  if (name == "trainer") return settings_markdown(TrainerConfig::settings(), {{"default", TrainerConfig{}}});
  if (name == "sim") return settings_markdown(SimNodeConfig::settings(), {{"default", SimNodeConfig{}}});
  if (name == "agent") return settings_markdown(AgentNodeConfig::settings(), {{"default", AgentNodeConfig{}}});
  if (name == "policy") return settings_markdown(PolicyNodeConfig::settings(), {{"default", PolicyNodeConfig{}}});
  std::string known;
  for (const auto& doc : settings_docs()) known += (known.empty() ? "" : ", ") + doc.name;
  throw std::invalid_argument("no settings table '" + name + "' (" + known + ")");
}

std::string with_settings_table(const std::string& text, const std::string& name, const std::string& table) {
  const std::string begin = "<!-- settings:" + name + ":begin -->", end = "<!-- settings:" + name + ":end -->";
  const auto b = text.find(begin);
  const auto e = text.find(end);
  if (b == std::string::npos || e == std::string::npos || e < b) {
    throw std::invalid_argument("no " + begin + " ... " + end + " markers");
  }
  return text.substr(0, b + begin.size()) + "\n" + table + text.substr(e);
}

}  // namespace opac
