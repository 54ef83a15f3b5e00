// The docs' tables of settings are the generated ones: each table between
// its markers in docs/ is what the settings' one description makes
// (opac_settings_docs --write PACKAGE_ROOT rewrites them). And the
// description reaches every way a setting is given: set(), validate() and
// to_yaml() of each configuration name the same settings.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "opac/learner/learner_config.hpp"
#include "opac/ros/agent_node_config.hpp"
#include "opac/ros/mujoco_sim_node.hpp"
#include "opac/ros/policy_node_config.hpp"
#include "opac/ros/settings_docs.hpp"
#include "opac/training/trainer_config.hpp"

#ifndef OPAC_SOURCE_DIR
#error "OPAC_SOURCE_DIR must name the package root"
#endif

namespace {

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(SettingsDocs, CommittedTablesAreTheGeneratedOnes) {
  std::vector<std::string> names;
  for (const auto& doc : opac::settings_docs()) names.push_back(doc.name);
  EXPECT_EQ(names, (std::vector<std::string>{"learner", "trainer", "sim", "agent", "policy"}));
  for (const auto& doc : opac::settings_docs()) {
    const std::string text = read_file(std::string(OPAC_SOURCE_DIR) + "/" + doc.file);
    ASSERT_FALSE(text.empty()) << doc.file;
    EXPECT_EQ(text, opac::with_settings_table(text, doc.name, opac::settings_markdown(doc.name)))
        << "the " << doc.name << " table of " << doc.file
        << " is not the generated one: run opac_settings_docs --write <package root>";
  }
}

TEST(SettingsDocs, EveryTableNamesEverySetting) {
  const std::vector<std::pair<std::string, std::vector<std::string>>> tables = {
      {"learner", opac::LearnerConfig::field_names()},
      {"trainer", opac::TrainerConfig::settings().names()},
      {"sim", opac::SimNodeConfig::settings().names()},
      {"agent", opac::AgentNodeConfig::settings().names()},
      {"policy", opac::PolicyNodeConfig::settings().names()},
  };
  for (const auto& [table, names] : tables) {
    const std::string text = opac::settings_markdown(table);
    for (const auto& n : names) EXPECT_NE(text.find("| `" + n + "` |"), std::string::npos) << table << ": " << n;
  }
  EXPECT_THROW(opac::settings_markdown("nope"), std::invalid_argument);
}

TEST(SettingsDocs, MarkersAreRequired) {
  EXPECT_THROW(opac::with_settings_table("no markers here", "sim", "x"), std::invalid_argument);
  EXPECT_EQ(opac::with_settings_table("a\n<!-- settings:sim:begin -->\nold\n<!-- settings:sim:end -->\nb", "sim", "new\n"),
            "a\n<!-- settings:sim:begin -->\nnew\n<!-- settings:sim:end -->\nb");
}

// One description, every use: what to_yaml writes, set() reads back, and a
// value out of range is refused by set() and by validate() alike.
TEST(SettingsDocs, SimParametersRoundTripAndRefuseOutOfRange) {
  opac::SimNodeConfig source;
  source.mode = opac::SimMode::kRealtime;
  source.seed = 77;
  source.visual_rate = 12.5;
  source.frame_prefix = "eval/";
  opac::SimNodeConfig copy;
  const auto& table = opac::SimNodeConfig::settings();
  for (const auto& s : table.settings()) table.set(copy, s.name, s.get(source, 17));
  EXPECT_EQ(table.to_yaml(copy), table.to_yaml(source));

  opac::SimNodeConfig c;
  const std::string before = table.to_yaml(c);
  EXPECT_THROW(table.set(c, "visual_rate", "0"), std::invalid_argument);
  EXPECT_THROW(table.set(c, "episode_limit", "-3"), std::invalid_argument);
  EXPECT_THROW(table.set(c, "mode", "fast"), std::invalid_argument);
  EXPECT_THROW(table.set(c, "publish_tf", "maybe"), std::invalid_argument);
  EXPECT_THROW(table.set(c, "nope", "1"), std::invalid_argument);
  EXPECT_EQ(table.to_yaml(c), before);
  c.marker_rate = -1.0;
  try {
    opac::validate_sim_node_config(c);
    FAIL() << "a negative marker_rate passed validation";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("~marker_rate"), std::string::npos) << e.what();
  }
}

}  // namespace
