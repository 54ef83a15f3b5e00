// The robot model a task spec names (internal to src/sim): an MJCF file, or
// a URDF with the spec's actuators, base and floor added, compiled whole
// (no static bodies fused, so every link stays a named body).
#pragma once

#include <mujoco/mujoco.h>

#include <memory>
#include <mutex>
#include <string>

#include "opac/sim/mujoco_task.hpp"
#include "spec_yaml.hpp"

namespace opac {
namespace spec {

// Where the spec's `model:` points: a path relative to the spec's folder
// (else to the model directory), or "param:NAME" for a ROS parameter.
struct ModelReference {
  std::string path;       // resolved file path ("" for a parameter)
  std::string parameter;  // the ROS parameter's name ("" for a file)
  bool urdf = false;
};

// MuJoCo's XML parser keeps the last model it parsed in a global, which
// mj_saveLastXML writes out: two loads at once (evaluation threads, two
// sims in one nodelet manager) would mix their models. Every mj_loadXML of
// the core, and a URDF's load-and-save, holds this.
std::recursive_mutex& xml_mutex();

ModelReference resolve_model(const Node& root, const std::string& spec_file, const std::string& override_path);

// Loads the model. `text` is the model's own text where the caller read it
// (a ROS parameter); otherwise the file is read. Throws TaskSpecError.
MjModelPtr load_model(const Node& root, const ModelReference& ref,
                                                    const std::string& text);

}  // namespace spec
}  // namespace opac
