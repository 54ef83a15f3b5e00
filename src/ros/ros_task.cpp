#include "opac/ros/ros_task.hpp"

#include <stdexcept>

#include "opac/sim/task_registry.hpp"

namespace opac {

std::unique_ptr<MujocoTask> make_task_of_node(const ros::NodeHandle& nh, const TaskSpec& spec,
                                              const std::string& model_path, int episode_limit, bool randomize) {
  TaskOptions options;
  options.randomize = randomize;
  options.model_path = model_path;
  options.episode_limit = episode_limit;
  const std::string parameter = model_parameter(spec);
  if (!parameter.empty() && model_path.empty()) {
    if (!nh.getParam(parameter, options.model_text) || options.model_text.empty()) {
      throw std::invalid_argument("task " + spec.name + ": its model is the parameter " + nh.resolveName(parameter) +
                                  ", which is not set (or empty)");
    }
  }
  return std::make_unique<MujocoTask>(spec, options);
}

std::unique_ptr<MujocoTask> make_task_of_node(const ros::NodeHandle& nh, const std::string& task,
                                              const std::string& model_path, int episode_limit, bool randomize) {
  return make_task_of_node(nh, find_task_spec(task), model_path, episode_limit, randomize);
}

}  // namespace opac
