// The opac_policy node's private parameters (~name), with their defaults:
// one table describes each (name, member, parser, range, help); reading,
// validation, the warning about unknown parameters and docs/ros_api.md's
// table all come from it. What needs the checkpoint's task (safe_command's
// and target_frames' lengths, safe_command's control ranges) is checked by
// PolicyNode once the task is known.
#pragma once

#include <ros/ros.h>

#include <string>
#include <vector>

#include "opac/util/settings.hpp"

namespace opac {

struct PolicyNodeConfig {
  std::string checkpoint;  // required
  std::string model_path;  // empty: the spec's model
  double realtime_factor = 1.0;
  double stale_periods = 3.0;
  std::vector<double> safe_command;        // empty: all zero
  std::string world_frame = "world";
  std::string base_frame;                  // empty: the spec's base body
  std::vector<std::string> target_frames;  // empty: the targets' names

  static const SettingTable<PolicyNodeConfig>& settings();
};

// Reads the private parameters (missing ones take their defaults) and
// validates them. Throws std::invalid_argument naming the parameter, its
// value and what is allowed, on a wrong type or an invalid value, and when
// ~checkpoint is missing.
PolicyNodeConfig read_policy_node_config(const ros::NodeHandle& private_nh);
void validate_policy_node_config(const PolicyNodeConfig& config);

}  // namespace opac
