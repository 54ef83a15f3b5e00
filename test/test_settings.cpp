// The settings' one parser and reader (opac/util/settings.hpp), and the
// presets as one table of changes to one base (LearnerConfig).
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "opac/learner/learner_config.hpp"
#include "opac/util/settings.hpp"

namespace {

using namespace opac;

TEST(SettingParser, BooleansInEverySpellingYamlAccepts) {
  for (const char* yes : {"true", "True", "TRUE", "yes", "Yes", "YES", "y", "Y", "on", "On", "ON", "1", " true "}) {
    EXPECT_TRUE(parse_setting_bool(yes)) << yes;
  }
  for (const char* no : {"false", "False", "FALSE", "no", "No", "NO", "n", "N", "off", "Off", "OFF", "0"}) {
    EXPECT_FALSE(parse_setting_bool(no)) << no;
  }
  for (const char* bad : {"", "2", "truth", "nope", "t"}) EXPECT_THROW(parse_setting_bool(bad), SettingParseError) << bad;
}

TEST(SettingParser, NumbersIntegersAndYamlsInfinities) {
  EXPECT_EQ(parse_setting_number("1e-3"), 1e-3);
  EXPECT_EQ(parse_setting_number("0.00029999999999999997"), 3e-4);  // 17 digits read back exactly
  EXPECT_TRUE(std::isinf(parse_setting_number(".inf")) && parse_setting_number(".inf") > 0);
  EXPECT_TRUE(std::isinf(parse_setting_number("-.Inf")) && parse_setting_number("-.Inf") < 0);
  EXPECT_TRUE(std::isnan(parse_setting_number(".nan")));
  EXPECT_THROW(parse_setting_number("1.5x"), SettingParseError);
  EXPECT_EQ(parse_setting_integer("-12"), -12);
  EXPECT_THROW(parse_setting_integer("1.5"), SettingParseError);
  EXPECT_THROW(parse_setting_integer("1e3"), SettingParseError);
  // A range check refuses what the parser reads of infinity.
  EXPECT_FALSE(NumberRange::any().contains(parse_setting_number(".inf")));
}

TEST(SettingParser, Lists) {
  EXPECT_EQ(parse_setting_integer_list("[256, 256]"), (std::vector<long long>{256, 256}));
  EXPECT_EQ(parse_setting_integer_list("400,300"), (std::vector<long long>{400, 300}));
  EXPECT_EQ(parse_setting_number_list("[0.5, -1e-2]"), (std::vector<double>{0.5, -1e-2}));
  EXPECT_EQ(parse_setting_text_list("[a, \"b c\"]"), (std::vector<std::string>{"a", "b c"}));
  EXPECT_THROW(parse_setting_integer_list("[]"), SettingParseError);
  EXPECT_THROW(parse_setting_number_list("[1, x]"), SettingParseError);
  EXPECT_THROW(parse_setting_text_list("[a, , b]"), SettingParseError);
  EXPECT_THROW(parse_setting_text_list("goal,"), SettingParseError);
  EXPECT_THROW(parse_setting_integer_list("256,"), SettingParseError);
}

TEST(SettingLines, KeysAndValuesInOrderWithTheirIndent) {
  const std::string text = "# a comment\ntrainer:\n  task: hopper\n  output_dir: \"/a: b\"\n\nlearner:\n  hidden: [1, 2]\n";
  using Lines = std::vector<std::pair<std::string, std::string>>;
  EXPECT_EQ(read_setting_lines(text), (Lines{{"trainer", ""}, {"  task", "hopper"}, {"  output_dir", "\"/a: b\""},
                                             {"learner", ""}, {"  hidden", "[1, 2]"}}));
  EXPECT_EQ(read_setting_lines(text, 2), (Lines{{"task", "hopper"}, {"output_dir", "\"/a: b\""}, {"hidden", "[1, 2]"}}));
}

TEST(SettingJson, QuotesAndTypedMembers) {
  EXPECT_EQ(json_quote("a\"b\\c\n"), "\"a\\\"b\\\\c\\u000a\"");
  LearnerConfig c = LearnerConfig::preset_config("td3", 17, 6);
  const std::string json = LearnerConfig::settings().json_members(c);
  EXPECT_NE(json.find("\"hidden\": [400, 300]"), std::string::npos) << json;
  EXPECT_NE(json.find("\"actor_kind\": \"deterministic\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"actor_target\": true"), std::string::npos) << json;
  EXPECT_NE(json.find("\"critic_lr\": 0.001"), std::string::npos) << json;
  EXPECT_NE(json.find("\"precision\": \"fp32\""), std::string::npos) << json;
}

// What the table's entries promise: each preset is the base with its
// changes (and target_entropy -act_dim), sac changes nothing.
TEST(Presets, EachIsTheBaseWithItsChanges) {
  const LearnerConfig base;
  EXPECT_EQ(base.preset, "sac");
  EXPECT_TRUE(LearnerConfig::preset_changes("sac").empty());
  for (const std::string& name : LearnerConfig::preset_names()) {
    LearnerConfig expected = base;
    for (const auto& [key, value] : LearnerConfig::preset_changes(name)) expected.set(key, value);
    expected.preset = name;
    expected.obs_dim = 17;
    expected.act_dim = 6;
    expected.target_entropy = -6;
    const LearnerConfig c = LearnerConfig::preset_config(name, 17, 6);
    EXPECT_EQ(c.to_yaml(), expected.to_yaml()) << name;
    EXPECT_NO_THROW(c.validate()) << name;
    // Every change changes something: no entry restates the base.
    for (const auto& [key, value] : LearnerConfig::preset_changes(name)) {
      EXPECT_NE(LearnerConfig::settings().text(c, key), LearnerConfig::settings().text(base, key)) << name << " " << key;
    }
  }
  EXPECT_THROW(LearnerConfig::preset_changes("nope"), std::invalid_argument);
}

}  // namespace
