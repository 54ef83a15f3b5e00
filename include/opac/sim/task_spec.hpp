// A task spec: one YAML file that names a robot model (MJCF or URDF) and a
// behaviour (observation, reward and termination terms, reset noise). The
// terms are documented one by one in docs/tasks.md; config/tasks/ holds the
// six benchmark tasks as specs.
//
// This header holds the spec as read (its file, text and hash); MujocoTask
// (mujoco_task.hpp) compiles it against the model.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

namespace opac {

// A spec that cannot be read, parsed or compiled: the message starts with
// "<file>:<line>: " where the line is known.
class TaskSpecError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct TaskSpec {
  std::string file;  // where it was read from ("" for a spec given as text)
  std::string text;  // the YAML, as written
  std::string name;  // its `name:`
  std::string hash;  // 16 hex digits: FNV-1a 64 of the text
};

// Reads a spec file and its name. Throws TaskSpecError naming the file when
// it is missing, unreadable, not YAML, or has no `name:`.
TaskSpec read_task_spec(const std::string& path);

// A spec from text; `file` is what messages call it and what relative model
// paths are relative to.
TaskSpec task_spec_from_text(const std::string& text, const std::string& file);

// The ROS parameter a spec's model is read from (its `model: param:NAME`),
// or "" for a model file.
std::string model_parameter(const TaskSpec& spec);

// FNV-1a 64 of `bytes`, as 16 lowercase hex digits.
std::string fnv1a64_hex(const std::string& bytes);

}  // namespace opac
