#include "opac/sim/task_spec.hpp"

#include "spec_yaml.hpp"

#include <cctype>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace opac {

std::string fnv1a64_hex(const std::string& bytes) {
  uint64_t h = 14695981039346656037ull;
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char out[17];
  std::snprintf(out, sizeof(out), "%016llx", static_cast<unsigned long long>(h));
  return out;
}

TaskSpec task_spec_from_text(const std::string& text, const std::string& file) {
  TaskSpec s;
  s.file = file;
  s.text = text;
  s.hash = fnv1a64_hex(text);
  const std::string where = spec::file_label(file);
  const YAML::Node root = spec::load(text, file).yaml;
  if (!root.IsMap()) throw TaskSpecError(where + ": a task spec is a YAML map");
  const YAML::Node name = root["name"];
  if (!name.IsDefined() || !name.IsScalar() || name.as<std::string>().empty()) {
    throw TaskSpecError(where + ": the spec has no 'name:'");
  }
  s.name = name.as<std::string>();
  for (char c : s.name) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-')) {
      throw TaskSpecError(where + ":" + std::to_string(name.Mark().line + 1) + ": a task's name is letters, digits, _ and -, got '" + s.name + "'");
    }
  }
  return s;
}

std::string model_parameter(const TaskSpec& spec) {
  const YAML::Node model = spec::load(spec.text, spec.file).yaml["model"];
  if (!model.IsDefined() || !model.IsScalar()) return "";
  const std::string m = model.as<std::string>();
  return m.rfind("param:", 0) == 0 ? m.substr(6) : "";
}

TaskSpec read_task_spec(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw TaskSpecError("cannot read task spec '" + path + "': no such file or not readable");
  std::stringstream text;
  text << in.rdbuf();
  return task_spec_from_text(text.str(), path);
}

}  // namespace opac
