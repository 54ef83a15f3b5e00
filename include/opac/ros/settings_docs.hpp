// The docs' tables of settings, generated from the settings' one
// description (LearnerConfig::settings(), TrainerConfig::settings(), and
// the nodes' SimNodeConfig, AgentNodeConfig and PolicyNodeConfig). Each table stands in a docs file between
// "<!-- settings:NAME:begin -->" and "<!-- settings:NAME:end -->";
// opac_settings_docs --write rewrites them, and test_settings_docs fails when
// a committed table differs from the generated one.
#pragma once

#include <string>
#include <vector>

namespace opac {

struct SettingsDoc {
  std::string name;  // the marker's NAME: learner, trainer, sim, agent, policy
  std::string file;  // the docs file, relative to the package root
};

// The tables and where each goes.
const std::vector<SettingsDoc>& settings_docs();

// The Markdown table of `name` (one of settings_docs()' names); throws
// std::invalid_argument for another name.
std::string settings_markdown(const std::string& name);

// `text` with what stands between the markers of `name` replaced by
// `table`; throws std::invalid_argument when the markers are missing.
std::string with_settings_table(const std::string& text, const std::string& name, const std::string& table);

}  // namespace opac
