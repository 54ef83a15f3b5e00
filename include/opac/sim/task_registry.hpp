// The tasks: each a task spec (task_spec.hpp). A task is named by a spec
// file's path, or by the name of a spec in the task directory (the
// package's config/tasks/, or $OPAC_TASK_DIR): walker2d, hopper,
// half_cheetah, ant, humanoid, inverted_pendulum, and any other spec there.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "opac/sim/mujoco_task.hpp"

namespace opac {

// The names of the specs in the task directory: the paper's six first, in
// the paper's order, then any others by name.
std::vector<std::string> task_names();

// Folder of the shipped specs: $OPAC_TASK_DIR when set, else the package's
// config/tasks/ folder.
std::string task_directory();

// Folder of the shipped models: $OPAC_MODEL_DIR when set, else the package's
// models/ folder. A spec's relative model path is looked for beside the
// spec first, then here.
std::string model_directory();

// Whether `task` is a spec file's path (it has a '/' or ends in .yaml or
// .yml) rather than a task's name.
bool is_task_spec_path(const std::string& task);

// The spec of a task name or spec path. Throws std::invalid_argument on an
// unknown name (listing the known ones) and TaskSpecError on a spec that
// cannot be read.
TaskSpec find_task_spec(const std::string& task);

// The shipped model file of a named task (throws on an unknown name).
std::string default_model_path(const std::string& task);

// A task by name or spec path; a non-empty model_path replaces the spec's
// model, a non-zero episode_limit the spec's; `randomize` applies the
// spec's randomisation (a training environment). Throws
// std::invalid_argument on an unknown name and std::runtime_error
// (TaskSpecError) on a spec or model that cannot be loaded or does not fit.
std::unique_ptr<MujocoTask> make_task(const std::string& task, const std::string& model_path = "",
                                      int episode_limit = 0, bool randomize = false);

}  // namespace opac
