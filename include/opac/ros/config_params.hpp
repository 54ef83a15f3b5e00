// The nodes' parameters on the ROS parameter server: a setting table's
// private parameters (apply_setting_params), the learner's and the trainer's
// fields (what the launch files load from config/*.yaml: every field the
// core knows, under <ns>/learner/<field> and <ns>/trainer/<field>, applied
// on top of the preset's defaults), and the warning about private parameters
// no node reads. A parameter of the wrong type or value, or an unknown field
// under learner/ or trainer/, throws std::invalid_argument naming it.
#pragma once

#include <ros/ros.h>

#include <string>
#include <vector>

#include "opac/learner/learner_config.hpp"
#include "opac/training/trainer.hpp"
#include "opac/util/settings.hpp"

namespace opac {

// The text form of a parameter's value, as the settings' parser reads it
// (a list as "a,b,c"); throws std::invalid_argument for a dictionary.
std::string param_text(XmlRpc::XmlRpcValue& value, const std::string& name);

// Every setting of `table` that `nh` has a parameter for, set from it.
template <typename Config>
void apply_setting_params(const ros::NodeHandle& nh, const SettingTable<Config>& table, Config& config) {
  for (const auto& s : table.settings()) {
    XmlRpc::XmlRpcValue value;
    if (nh.getParam(s.name, value)) table.set(config, s.name, param_text(value, nh.resolveName(s.name)));
  }
}

void apply_learner_params(const ros::NodeHandle& nh, LearnerConfig& config);
void apply_trainer_params(const ros::NodeHandle& nh, TrainerConfig& config);

// The private parameters among `all` (full names, as getParamNames gives
// them) under namespace `ns` whose first name below it is not in `known`
// ("learner" stands for ~learner/hidden too): each once, sorted.
std::vector<std::string> unknown_params(const std::vector<std::string>& all, const std::string& ns,
                                        const std::vector<std::string>& known);

// ROS_WARN "<node>: unknown parameter ~NAME is ignored" for each private
// parameter of `private_nh` not in `known`.
void warn_unknown_params(const ros::NodeHandle& private_nh, const std::vector<std::string>& known,
                         const std::string& node);

// Throws std::invalid_argument unless `frame` (the value of parameter
// ~`name`) can name a tf2 frame: not empty (unless `may_be_empty`) and not
// starting with '/'.
void check_frame_param(const std::string& name, const std::string& frame, bool may_be_empty = false);

}  // namespace opac
