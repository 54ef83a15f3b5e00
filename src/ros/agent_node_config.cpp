#include "opac/ros/agent_node_config.hpp"

#include <climits>
#include <utility>

#include "opac/learner/learner_config.hpp"
#include "opac/ros/config_params.hpp"

namespace opac {
namespace {

// The learner's presets, each its own name.
std::vector<std::pair<std::string, std::string>> preset_choices() {
  std::vector<std::pair<std::string, std::string>> out;
  for (const std::string& p : LearnerConfig::preset_names()) out.emplace_back(p, p);
  return out;
}

// ~mode: train, the only one; another (an old launch file's play) is refused
// saying where a policy runs.
Setting<AgentNodeConfig> mode_setting() {
  Setting<AgentNodeConfig> s = choice_setting(
      "mode", &AgentNodeConfig::mode, {{"train", std::string("train")}},
      "the only mode: the agent trains. Any other value (an old launch file's `play`) is refused at start, saying "
      "that a checkpoint's policy runs in `opac_policy` (`evaluate.launch`)");
  const auto parse = s.set;
  s.set = [parse](AgentNodeConfig& c, const std::string& text) {
    try {
      parse(c, text);
    } catch (const SettingParseError&) {
      throw SettingParseError("train: the agent only trains; a checkpoint's policy runs as a controller in "
                              "opac_policy (rosrun opac opac_policy _checkpoint:=FILE, or evaluate.launch)");
    }
  };
  return s;
}

}  // namespace

const SettingTable<AgentNodeConfig>& AgentNodeConfig::settings() {
  using C = AgentNodeConfig;
  static const SettingTable<C> table(
      "opac_agent", 6,
      {
          text_setting("task", &C::task, false,
                       "a task's name or a spec file's path; must equal the sims' task (a trained policy runs as a "
                       "controller in `opac_policy`, not here)"),
          choice_setting("preset", &C::preset, preset_choices(),
                         "the learner's preset: its networks, learning rates and batch, as `opac_train`'s "
                         "(`run_defaults.hpp`)"),
          integer_setting("seed", &C::seed, 0, LLONG_MAX,
                          "run seed: environments' resets, exploration, replay sampling, initialisation"),
          text_setting("train_namespace", &C::train_namespace, false, "namespace of the training sim"),
          text_setting("eval_namespace", &C::eval_namespace, false, "namespace of the evaluation sim"),
          text_setting("service_namespace", &C::service_namespace, false,
                       "where the services (`train`, `pause`, `evaluate`, `save_checkpoint`, `load_checkpoint`) and "
                       "`status` live"),
          text_setting("log_dir", &C::log_dir, true,
                       "where the run writes `config.yaml`, `eval.csv`, `episodes.csv`, `checkpoint.bin` and "
                       "`best.bin` (the policy to deploy); \"\" = `~/.ros/opac/<task>_<preset>_seed<seed>` "
                       "(`$ROS_HOME/opac/...` when ROS_HOME is set)"),
          text_setting("checkpoint_dir", &C::checkpoint_dir, true,
                       "the only folder `save_checkpoint` and `load_checkpoint` serve: relative paths resolve inside "
                       "it; paths outside, `..` escapes and symlinks that lead out are refused, and so is saving "
                       "over a file that is not an opac checkpoint; \"\" = `log_dir`"),
          text_setting("checkpoint", &C::checkpoint, true,
                       "a checkpoint to load at start-up (read from anywhere, as the launch file is trusted); "
                       "\"\" = none. The resumed run keeps the checkpoint's precision unless `learner/precision` "
                       "says another"),
          bool_setting("autostart", &C::autostart, "train to `trainer/total_steps` at once (the launch files set it)"),
          mode_setting(),
          number_setting("sim_timeout", &C::sim_timeout, NumberRange::positive(),
                         "seconds to wait for a sim: at start-up, for each step, and for a sim that died to come "
                         "back"),
          number_setting("status_rate", &C::status_rate, NumberRange::positive(), "Hz of `status` (`/opac/status`)"),
      },
      "~");
  return table;
}

std::vector<std::string> AgentNodeConfig::parameter_names() {
  std::vector<std::string> names = settings().names();
  names.insert(names.end(), {"learner", "trainer"});
  return names;
}

AgentNodeConfig read_agent_node_config(const ros::NodeHandle& private_nh) {
  AgentNodeConfig c;
  apply_setting_params(private_nh, AgentNodeConfig::settings(), c);
  validate_agent_node_config(c);
  return c;
}

void validate_agent_node_config(const AgentNodeConfig& config) { AgentNodeConfig::settings().validate(config); }

}  // namespace opac
