#include "opac/sim/task_registry.hpp"

#include <cstdlib>
#include <functional>
#include <map>
#include <stdexcept>

#ifndef OPAC_DEFAULT_MODEL_DIR
#error "OPAC_DEFAULT_MODEL_DIR must be defined by the build"
#endif

namespace opac {
namespace {

using Factory = std::function<std::unique_ptr<MujocoTask>(const std::string&, int)>;

template <typename Task>
Factory factory() {
  return [](const std::string& path, int limit) { return std::make_unique<Task>(path, limit); };
}

const std::map<std::string, Factory>& registry() {
  static const std::map<std::string, Factory> tasks = {
      {"walker2d", factory<Walker2dTask>()},       {"hopper", factory<HopperTask>()},
      {"half_cheetah", factory<HalfCheetahTask>()}, {"ant", factory<AntTask>()},
      {"humanoid", factory<HumanoidTask>()},       {"inverted_pendulum", factory<InvertedPendulumTask>()},
  };
  return tasks;
}

std::string known_names() {
  std::string s;
  for (const auto& name : task_names()) s += (s.empty() ? "" : ", ") + name;
  return s;
}

const Factory& lookup(const std::string& name) {
  const auto it = registry().find(name);
  if (it == registry().end()) throw std::invalid_argument("unknown task '" + name + "' (known: " + known_names() + ")");
  return it->second;
}

}  // namespace

std::vector<std::string> task_names() {
  return {"walker2d", "hopper", "half_cheetah", "ant", "humanoid", "inverted_pendulum"};
}

std::string model_directory() {
  const char* dir = std::getenv("OPAC_MODEL_DIR");
  return dir != nullptr && *dir != '\0' ? std::string(dir) : std::string(OPAC_DEFAULT_MODEL_DIR);
}

std::string default_model_path(const std::string& task) {
  lookup(task);
  return model_directory() + "/" + task + ".xml";
}

std::unique_ptr<MujocoTask> make_task(const std::string& name, const std::string& model_path, int episode_limit) {
  const Factory& make = lookup(name);
  return make(model_path.empty() ? default_model_path(name) : model_path, episode_limit);
}

}  // namespace opac
