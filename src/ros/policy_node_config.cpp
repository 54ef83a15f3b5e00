#include "opac/ros/policy_node_config.hpp"

#include <stdexcept>
#include <string>
#include <vector>

#include "opac/ros/config_params.hpp"

namespace opac {
namespace {

// `list` (a list setting of `member`) that also reads "[]" and "" (an empty
// YAML list, as param_text gives it) as the empty list: its default, which
// the node fills in from the task.
template <typename T>
Setting<PolicyNodeConfig> or_empty(Setting<PolicyNodeConfig> list, std::vector<T> PolicyNodeConfig::*member) {
  const auto parse = list.set;
  list.set = [parse, member](PolicyNodeConfig& c, const std::string& text) {
    const std::string v = trim_setting_text(text);
    if (v.empty() || v == "[]") {
      (c.*member).clear();
    } else {
      parse(c, text);
    }
  };
  return list;
}

}  // namespace

const SettingTable<PolicyNodeConfig>& PolicyNodeConfig::settings() {
  using C = PolicyNodeConfig;
  static const SettingTable<C> table(
      "opac_policy", 6,
      {
          text_setting("checkpoint", &C::checkpoint, true,
                       "required: a checkpoint file of `opac_train` or `opac_agent` (a run's `best.bin` is the "
                       "policy to deploy); its policy runs on the task spec it carries"),
          text_setting("model_path", &C::model_path, true,
                       "the robot's model instead of the spec's; \"\" = the spec's (a spec's `model: param:NAME` is "
                       "read from the parameter server)"),
          number_setting("realtime_factor", &C::realtime_factor, NumberRange::positive(),
                         "simulated seconds per wall second of what it drives (a sim running faster or slower: its "
                         "factor): the control period in wall time is the spec's over it"),
          number_setting("stale_periods", &C::stale_periods, NumberRange::at_least(1.0),
                         "joint states older than this many control periods are stale: the safe command goes out"),
          or_empty(number_list_setting("safe_command", &C::safe_command, NumberRange::any(),
                                       "what is sent while the states are stale or unusable, one value per actuator "
                                       "in its units, within its control range; `[]` = all zero. A position "
                                       "actuator's value is not used: it holds its joint's last measured position"),
                   &C::safe_command),
          text_setting("world_frame", &C::world_frame, false, "the world's tf frame"),
          text_setting("base_frame", &C::base_frame, true,
                       "the floating base's tf frame: its pose in `world_frame` is the free joint's; \"\" = the "
                       "spec's base body's name"),
          or_empty(text_list_setting("target_frames", &C::target_frames,
                                     "one tf frame per target of the spec, in the spec's order; `[]` = the targets' "
                                     "names"),
                   &C::target_frames),
      },
      "~");
  return table;
}

PolicyNodeConfig read_policy_node_config(const ros::NodeHandle& private_nh) {
  PolicyNodeConfig c;
  apply_setting_params(private_nh, PolicyNodeConfig::settings(), c);
  validate_policy_node_config(c);
  return c;
}

void validate_policy_node_config(const PolicyNodeConfig& c) {
  if (c.checkpoint.empty()) {
    throw std::invalid_argument("~checkpoint is required: the checkpoint file whose policy to run");
  }
  PolicyNodeConfig::settings().validate(c);
  check_frame_param("world_frame", c.world_frame);
  check_frame_param("base_frame", c.base_frame, /*may_be_empty=*/true);
  for (size_t i = 0; i < c.target_frames.size(); ++i) {
    check_frame_param("target_frames[" + std::to_string(i) + "]", c.target_frames[i]);
  }
}

}  // namespace opac
