// Reads the learner's and the trainer's fields from the ROS parameter server
// (what the launch files load from config/*.yaml): every field the core
// knows, under <ns>/learner/<field> and <ns>/trainer/<field>, is applied on
// top of the preset's defaults. A parameter of the wrong type or value, or
// an unknown field under those namespaces, throws std::invalid_argument
// naming it.
#pragma once

#include <ros/ros.h>

#include <string>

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

}  // namespace opac
