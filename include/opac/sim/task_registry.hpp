// The tasks by name: walker2d, hopper, half_cheetah, ant, humanoid,
// inverted_pendulum.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "opac/sim/tasks.hpp"

namespace opac {

std::vector<std::string> task_names();

// Folder of the shipped models: $OPAC_MODEL_DIR when set, else the package's
// models/ folder as built.
std::string model_directory();

// The shipped model file of a task (throws on an unknown task name).
std::string default_model_path(const std::string& task);

// A task by name; an empty model_path takes the shipped model. Throws
// std::invalid_argument on an unknown name (listing the known ones) and
// std::runtime_error on a model that cannot be loaded or does not fit.
std::unique_ptr<MujocoTask> make_task(const std::string& name, const std::string& model_path = "",
                                      int episode_limit = kDefaultEpisodeLimit);

}  // namespace opac
