// The opac_agent node's private parameters (~name), with their defaults:
// one table describes each (name, member, parser, range, help); reading,
// validation, the warning about unknown parameters and docs/ros_api.md's
// table all come from it. The learner's and the trainer's fields, under
// ~learner/ and ~trainer/, are not in it: apply_learner_params and
// apply_trainer_params (config_params.hpp) read them.
#pragma once

#include <ros/ros.h>

#include <cstdint>
#include <string>
#include <vector>

#include "opac/util/settings.hpp"

namespace opac {

struct AgentNodeConfig {
  std::string task = "walker2d";  // a task's name or a spec's path
  std::string preset = "opac_mean";
  uint64_t seed = 0;
  std::string train_namespace = "train";
  std::string eval_namespace = "eval";
  std::string service_namespace = "/opac";
  std::string log_dir;         // empty: $ROS_HOME/opac/<task>_<preset>_seed<seed>
  std::string checkpoint_dir;  // empty: the log folder
  std::string checkpoint;      // empty: none
  bool autostart = false;
  std::string mode = "train";  // the only one
  double sim_timeout = 30.0;   // seconds
  double status_rate = 1.0;    // Hz

  static const SettingTable<AgentNodeConfig>& settings();
  // The private names the node reads: the table's, and the groups learner
  // and trainer.
  static std::vector<std::string> parameter_names();
};

// Reads the private parameters (missing ones take their defaults) and
// validates them. Throws std::invalid_argument naming the parameter, its
// value and what is allowed, on a wrong type or an invalid value, and for a
// mode other than train. The task is checked when its spec is looked up,
// against the sims' when they answer (AgentNode).
AgentNodeConfig read_agent_node_config(const ros::NodeHandle& private_nh);
void validate_agent_node_config(const AgentNodeConfig& config);

}  // namespace opac
