// A task for a ROS node: by name or spec path, with a spec's `model:
// param:NAME` read from the parameter server (a robot_description).
#pragma once

#include <ros/ros.h>

#include <memory>
#include <string>

#include "opac/sim/mujoco_task.hpp"

namespace opac {

// As make_task (task_registry.hpp); a model parameter is looked up from
// `nh` (a relative name in its namespace). Throws std::invalid_argument
// when the parameter is not set.
std::unique_ptr<MujocoTask> make_task_of_node(const ros::NodeHandle& nh, const std::string& task,
                                              const std::string& model_path = "", int episode_limit = 0,
                                              bool randomize = false);

// A task from a spec (a checkpoint's), as above.
std::unique_ptr<MujocoTask> make_task_of_node(const ros::NodeHandle& nh, const TaskSpec& spec,
                                              const std::string& model_path = "", int episode_limit = 0,
                                              bool randomize = false);

}  // namespace opac
