// The agent's and the policy node's private parameters (AgentNodeConfig,
// PolicyNodeConfig), without a master: each table's defaults, every kind of
// bad value refused by set() naming the parameter and its value and
// changing nothing, validate()'s ranges and the policy's cross-setting
// rules, and the names the nodes read (the rest are warned about:
// unknown_params).
//
//   Agent*     AgentNodeConfig
//   Policy*    PolicyNodeConfig
//   NodeParams the shared checks of config_params.hpp
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "core_test_support.hpp"
#include "opac/learner/learner_config.hpp"
#include "opac/ros/agent_node_config.hpp"
#include "opac/ros/config_params.hpp"
#include "opac/ros/policy_node_config.hpp"

namespace opac {
namespace {

using opac_test::expect_throw_with;

struct BadValue {
  std::string name, value;
  std::string allowed;  // a part of what the message says is allowed
};

// Each of `bad` is refused by set(), the message naming the parameter, the
// value and what is allowed, and `config` stays as it was.
template <typename Config>
void expect_refused(const SettingTable<Config>& table, const Config& config, const std::vector<BadValue>& bad) {
  for (const BadValue& b : bad) {
    SCOPED_TRACE(b.name + " = " + b.value);
    Config c = config;
    expect_throw_with<std::invalid_argument>([&] { table.set(c, b.name, b.value); },
                                             {"~" + b.name, "'" + b.value + "'", b.allowed});
    EXPECT_EQ(table.to_yaml(c), table.to_yaml(config));
  }
}

// What to_yaml writes, set() reads back into a default config.
template <typename Config>
void expect_round_trip(const SettingTable<Config>& table, const Config& source) {
  Config copy;
  for (const auto& s : table.settings()) table.set(copy, s.name, s.get(source, 17));
  EXPECT_EQ(table.to_yaml(copy), table.to_yaml(source));
}

// ---------------------------------------------------------------------------
// AgentNodeConfig
// ---------------------------------------------------------------------------
TEST(AgentNodeConfig, DefaultsAreTheNodesOfOld) {
  const AgentNodeConfig c;
  EXPECT_EQ(c.task, "walker2d");
  EXPECT_EQ(c.preset, "opac_mean");
  EXPECT_EQ(c.seed, 0u);
  EXPECT_EQ(c.train_namespace, "train");
  EXPECT_EQ(c.eval_namespace, "eval");
  EXPECT_EQ(c.service_namespace, "/opac");
  EXPECT_EQ(c.log_dir, "");
  EXPECT_EQ(c.checkpoint_dir, "");
  EXPECT_EQ(c.checkpoint, "");
  EXPECT_FALSE(c.autostart);
  EXPECT_EQ(c.mode, "train");
  EXPECT_EQ(c.sim_timeout, 30.0);
  EXPECT_EQ(c.status_rate, 1.0);
  EXPECT_NO_THROW(validate_agent_node_config(c));
}

TEST(AgentNodeConfig, TableNamesEveryParameterOnce) {
  EXPECT_EQ(AgentNodeConfig::settings().names(),
            (std::vector<std::string>{"task", "preset", "seed", "train_namespace", "eval_namespace",
                                      "service_namespace", "log_dir", "checkpoint_dir", "checkpoint", "autostart",
                                      "mode", "sim_timeout", "status_rate"}));
  // The node reads the groups learner/ and trainer/ too.
  std::vector<std::string> all = AgentNodeConfig::settings().names();
  all.insert(all.end(), {"learner", "trainer"});
  EXPECT_EQ(AgentNodeConfig::parameter_names(), all);
}

TEST(AgentNodeConfig, SetReadsEveryParameterAndRoundTrips) {
  const auto& table = AgentNodeConfig::settings();
  AgentNodeConfig c;
  table.set(c, "task", "hopper");
  table.set(c, "preset", "sac");
  table.set(c, "seed", "42");
  table.set(c, "train_namespace", "train2");
  table.set(c, "eval_namespace", "eval2");
  table.set(c, "service_namespace", "/opac2");
  table.set(c, "log_dir", "~/runs/a");
  table.set(c, "checkpoint_dir", "\"/tmp/ckpt\"");
  table.set(c, "checkpoint", "/tmp/ckpt/best.bin");
  table.set(c, "autostart", "true");
  table.set(c, "mode", "train");
  table.set(c, "sim_timeout", "2.5");
  table.set(c, "status_rate", "20");
  EXPECT_EQ(c.task, "hopper");
  EXPECT_EQ(c.preset, "sac");
  EXPECT_EQ(c.seed, 42u);
  EXPECT_EQ(c.train_namespace, "train2");
  EXPECT_EQ(c.eval_namespace, "eval2");
  EXPECT_EQ(c.service_namespace, "/opac2");
  EXPECT_EQ(c.log_dir, "~/runs/a");
  EXPECT_EQ(c.checkpoint_dir, "/tmp/ckpt");  // the quotes of a YAML string are not part of it
  EXPECT_EQ(c.checkpoint, "/tmp/ckpt/best.bin");
  EXPECT_TRUE(c.autostart);
  EXPECT_EQ(c.sim_timeout, 2.5);
  EXPECT_EQ(c.status_rate, 20.0);
  EXPECT_NO_THROW(validate_agent_node_config(c));
  expect_round_trip(table, c);
  expect_round_trip(table, AgentNodeConfig{});
}

TEST(AgentNodeConfig, BadValuesAreRefusedAndChangeNothing) {
  // The presets as the message lists them: "a, b, ... or z".
  std::string presets;
  const std::vector<std::string> names = LearnerConfig::preset_names();
  for (size_t i = 0; i < names.size(); ++i) presets += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + names[i];
  expect_refused(AgentNodeConfig::settings(), AgentNodeConfig{},
                 {
                     {"seed", "-1", "an integer >= 0"},
                     {"seed", "1.5", "an integer"},
                     {"seed", "many", "an integer"},
                     {"sim_timeout", "0", "a finite number > 0"},
                     {"sim_timeout", "-3", "a finite number > 0"},
                     {"sim_timeout", "inf", "a finite number > 0"},
                     {"sim_timeout", "soon", "a number"},
                     {"status_rate", "0", "a finite number > 0"},
                     {"status_rate", "nan", "a finite number > 0"},
                     {"preset", "ppo", presets},
                     {"autostart", "maybe", "true or false"},
                 });
}

TEST(AgentNodeConfig, ModeOtherThanTrainSaysWhereAPolicyRuns) {
  const auto& table = AgentNodeConfig::settings();
  AgentNodeConfig c;
  table.set(c, "mode", "train");
  for (const std::string mode : {"play", "eval", ""}) {
    SCOPED_TRACE(mode);
    expect_throw_with<std::invalid_argument>(
        [&] { table.set(c, "mode", mode); },
        {"~mode = '" + mode + "'", "the agent only trains", "opac_policy _checkpoint:=FILE", "evaluate.launch"});
    EXPECT_EQ(c.mode, "train");
  }
}

TEST(AgentNodeConfig, ValidateRefusesOutOfRangeNamingTheParameter) {
  AgentNodeConfig c;
  c.sim_timeout = 0.0;
  expect_throw_with<std::invalid_argument>([&] { validate_agent_node_config(c); }, {"~sim_timeout", "got 0"});
  c = AgentNodeConfig{};
  c.status_rate = -1.0;
  expect_throw_with<std::invalid_argument>([&] { validate_agent_node_config(c); }, {"~status_rate", "got -1"});
  c = AgentNodeConfig{};
  c.sim_timeout = std::nan("");
  expect_throw_with<std::invalid_argument>([&] { validate_agent_node_config(c); }, {"~sim_timeout"});
}

TEST(AgentNodeConfig, UnknownNamesAreRefusedNamingTheKnownOnes) {
  AgentNodeConfig c;
  expect_throw_with<std::invalid_argument>([&] { AgentNodeConfig::settings().set(c, "sim_timout", "3"); },
                                           {"~sim_timout", "known: task, preset", "status_rate"});
  // The node's warning: a private name outside the table and the groups.
  const std::vector<std::string> params = {
      "/opac_agent/task",          "/opac_agent/learner/hidden", "/opac_agent/trainer/total_steps",
      "/opac_agent/sim_timout",    "/opac_agent/checkpionts/x",  "/opac_agent2/nope",
      "/opac_agent/sim_timout",    "/train/sim/task",
  };
  EXPECT_EQ(unknown_params(params, "/opac_agent", AgentNodeConfig::parameter_names()),
            (std::vector<std::string>{"checkpionts", "sim_timout"}));
}

// ---------------------------------------------------------------------------
// PolicyNodeConfig
// ---------------------------------------------------------------------------
PolicyNodeConfig with_checkpoint() {
  PolicyNodeConfig c;
  c.checkpoint = "/tmp/best.bin";
  return c;
}

TEST(PolicyNodeConfig, DefaultsAreTheNodesOfOld) {
  const PolicyNodeConfig c;
  EXPECT_EQ(c.checkpoint, "");
  EXPECT_EQ(c.model_path, "");
  EXPECT_EQ(c.realtime_factor, 1.0);
  EXPECT_EQ(c.stale_periods, 3.0);
  EXPECT_TRUE(c.safe_command.empty());   // all zero
  EXPECT_EQ(c.world_frame, "world");
  EXPECT_EQ(c.base_frame, "");           // the spec's base body
  EXPECT_TRUE(c.target_frames.empty());  // the targets' names
  EXPECT_EQ(PolicyNodeConfig::settings().names(),
            (std::vector<std::string>{"checkpoint", "model_path", "realtime_factor", "stale_periods", "safe_command",
                                      "world_frame", "base_frame", "target_frames"}));
}

TEST(PolicyNodeConfig, CheckpointIsRequired) {
  expect_throw_with<std::invalid_argument>([] { validate_policy_node_config(PolicyNodeConfig{}); },
                                           {"~checkpoint is required", "the checkpoint file whose policy to run"});
  EXPECT_NO_THROW(validate_policy_node_config(with_checkpoint()));
}

TEST(PolicyNodeConfig, SetReadsEveryParameterAndRoundTrips) {
  const auto& table = PolicyNodeConfig::settings();
  PolicyNodeConfig c;
  table.set(c, "checkpoint", "/tmp/run/best.bin");
  table.set(c, "model_path", "/tmp/arm.urdf");
  table.set(c, "realtime_factor", "0.5");
  table.set(c, "stale_periods", "1");
  // As param_text gives a YAML list ([0.5, -0.25]), and as written by hand.
  table.set(c, "safe_command", "0.5,-0.25");
  EXPECT_EQ(c.safe_command, (std::vector<double>{0.5, -0.25}));
  table.set(c, "safe_command", "[0.5, -0.25, 3]");
  table.set(c, "world_frame", "map");
  table.set(c, "base_frame", "base_link");
  table.set(c, "target_frames", "goal,obstacle");
  EXPECT_EQ(c.checkpoint, "/tmp/run/best.bin");
  EXPECT_EQ(c.model_path, "/tmp/arm.urdf");
  EXPECT_EQ(c.realtime_factor, 0.5);
  EXPECT_EQ(c.stale_periods, 1.0);
  EXPECT_EQ(c.safe_command, (std::vector<double>{0.5, -0.25, 3.0}));
  EXPECT_EQ(c.world_frame, "map");
  EXPECT_EQ(c.base_frame, "base_link");
  EXPECT_EQ(c.target_frames, (std::vector<std::string>{"goal", "obstacle"}));
  EXPECT_NO_THROW(validate_policy_node_config(c));
  expect_round_trip(table, c);
  // An empty list (YAML's [], which param_text gives as "") is the default.
  table.set(c, "safe_command", "[]");
  table.set(c, "target_frames", "");
  EXPECT_TRUE(c.safe_command.empty());
  EXPECT_TRUE(c.target_frames.empty());
  expect_round_trip(table, c);
}

TEST(PolicyNodeConfig, BadValuesAreRefusedAndChangeNothing) {
  PolicyNodeConfig c = with_checkpoint();
  c.safe_command = {0.1, 0.2};
  c.target_frames = {"goal"};
  expect_refused(PolicyNodeConfig::settings(), c,
                 {
                     {"realtime_factor", "0", "a finite number > 0"},
                     {"realtime_factor", "-1", "a finite number > 0"},
                     {"realtime_factor", "inf", "a finite number > 0"},
                     {"realtime_factor", "fast", "a number"},
                     {"stale_periods", "0.5", "a finite number >= 1"},
                     {"stale_periods", "nan", "a finite number >= 1"},
                     {"safe_command", "0,zero", "a list of numbers"},
                     {"safe_command", "0,nan", "a list of numbers, each a finite number"},
                     {"safe_command", "[0, ]", "a list of numbers"},
                     {"target_frames", "goal,,obstacle", "a list of names, none empty"},
                 });
}

TEST(PolicyNodeConfig, ValidateRefusesOutOfRangeAndBadFrames) {
  struct Case {
    std::string name;  // what the message names
    void (*spoil)(PolicyNodeConfig&);
  };
  const std::vector<Case> cases = {
      {"~realtime_factor", [](PolicyNodeConfig& c) { c.realtime_factor = 0; }},
      {"~realtime_factor", [](PolicyNodeConfig& c) { c.realtime_factor = INFINITY; }},
      {"~stale_periods", [](PolicyNodeConfig& c) { c.stale_periods = 0.9; }},
      {"~world_frame is empty", [](PolicyNodeConfig& c) { c.world_frame = ""; }},
      {"~world_frame is '/world'", [](PolicyNodeConfig& c) { c.world_frame = "/world"; }},
      {"~base_frame is '/torso'", [](PolicyNodeConfig& c) { c.base_frame = "/torso"; }},
      {"~target_frames[1] is '/goal'", [](PolicyNodeConfig& c) { c.target_frames = {"a", "/goal"}; }},
  };
  for (const Case& k : cases) {
    SCOPED_TRACE(k.name);
    PolicyNodeConfig c = with_checkpoint();
    k.spoil(c);
    expect_throw_with<std::invalid_argument>([&] { validate_policy_node_config(c); }, {k.name});
  }
}

TEST(PolicyNodeConfig, UnknownNamesAreRefusedNamingTheKnownOnes) {
  PolicyNodeConfig c;
  expect_throw_with<std::invalid_argument>([&] { PolicyNodeConfig::settings().set(c, "safe_commands", "0"); },
                                           {"~safe_commands", "known: checkpoint", "target_frames"});
  const std::vector<std::string> params = {"/play/policy/checkpoint", "/play/policy/stale_period",
                                           "/play/policy/safe_command", "/play/sim/mode"};
  EXPECT_EQ(unknown_params(params, "/play/policy", PolicyNodeConfig::settings().names()),
            (std::vector<std::string>{"stale_period"}));
}

// ---------------------------------------------------------------------------
// The shared checks
// ---------------------------------------------------------------------------
TEST(NodeParams, FramesAreNotEmptyAndDoNotStartWithASlash) {
  EXPECT_NO_THROW(check_frame_param("world_frame", "world"));
  EXPECT_NO_THROW(check_frame_param("frame_prefix", "", /*may_be_empty=*/true));
  EXPECT_NO_THROW(check_frame_param("frame_prefix", "eval/", /*may_be_empty=*/true));
  expect_throw_with<std::invalid_argument>([] { check_frame_param("world_frame", ""); },
                                           {"parameter ~world_frame is empty; it must name a frame"});
  expect_throw_with<std::invalid_argument>(
      [] { check_frame_param("frame_prefix", "/eval", true); },
      {"parameter ~frame_prefix is '/eval'; tf2 frames do not start with '/'"});
}

TEST(NodeParams, UnknownParamsAreThoseOfTheNamespaceOnly) {
  // A node's own namespace, not a longer one that starts alike.
  EXPECT_EQ(unknown_params({"/sim/a", "/sim2/b", "/sim/c/d", "/sim"}, "/sim", {"a"}),
            (std::vector<std::string>{"c"}));
  EXPECT_TRUE(unknown_params({}, "/sim", {}).empty());
}

}  // namespace
}  // namespace opac
