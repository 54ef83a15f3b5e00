#include "opac/sim/task_registry.hpp"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>

#ifndef OPAC_DEFAULT_MODEL_DIR
#error "OPAC_DEFAULT_MODEL_DIR must be defined by the build"
#endif
#ifndef OPAC_DEFAULT_TASK_DIR
#error "OPAC_DEFAULT_TASK_DIR must be defined by the build"
#endif

namespace opac {
namespace {

namespace fs = std::filesystem;

const std::vector<std::string>& paper_tasks() {
  static const std::vector<std::string> names = {"walker2d", "hopper", "half_cheetah", "ant", "humanoid", "inverted_pendulum"};
  return names;
}

std::string from_environment(const char* variable, const char* fallback) {
  const char* dir = std::getenv(variable);
  return dir != nullptr && *dir != '\0' ? std::string(dir) : std::string(fallback);
}

std::string known_names() {
  std::string s;
  for (const auto& name : task_names()) s += (s.empty() ? "" : ", ") + name;
  return s;
}

std::string spec_path_of_name(const std::string& name) {
  const std::string path = task_directory() + "/" + name + ".yaml";
  if (!fs::exists(path)) {
    throw std::invalid_argument("unknown task '" + name + "' (known: " + known_names() + "; or give a spec file's path)");
  }
  return path;
}

}  // namespace

std::string task_directory() { return from_environment("OPAC_TASK_DIR", OPAC_DEFAULT_TASK_DIR); }
std::string model_directory() { return from_environment("OPAC_MODEL_DIR", OPAC_DEFAULT_MODEL_DIR); }

std::vector<std::string> task_names() {
  std::vector<std::string> names, others;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(task_directory(), ec)) {
    if (e.path().extension() != ".yaml") continue;
    const std::string name = e.path().stem().string();
    if (std::find(paper_tasks().begin(), paper_tasks().end(), name) == paper_tasks().end()) others.push_back(name);
  }
  for (const auto& name : paper_tasks())
    if (fs::exists(task_directory() + "/" + name + ".yaml")) names.push_back(name);
  std::sort(others.begin(), others.end());
  names.insert(names.end(), others.begin(), others.end());
  return names;
}

bool is_task_spec_path(const std::string& task) {
  const auto ends = [&](const std::string& s) { return task.size() >= s.size() && task.compare(task.size() - s.size(), s.size(), s) == 0; };
  return task.find('/') != std::string::npos || ends(".yaml") || ends(".yml");
}

TaskSpec find_task_spec(const std::string& task) {
  return read_task_spec(is_task_spec_path(task) ? task : spec_path_of_name(task));
}

std::string default_model_path(const std::string& task) {
  spec_path_of_name(task);
  return model_directory() + "/" + task + ".xml";
}

std::unique_ptr<MujocoTask> make_task(const std::string& task, const std::string& model_path, int episode_limit,
                                      bool randomize) {
  TaskOptions options;
  options.randomize = randomize;
  options.model_path = model_path;
  options.episode_limit = episode_limit;
  return std::make_unique<MujocoTask>(find_task_spec(task), options);
}

}  // namespace opac
