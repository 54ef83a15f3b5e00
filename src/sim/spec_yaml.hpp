// Reading a task spec's YAML (internal to src/sim): values with their line
// numbers, and errors that name the spec's file and line.
#pragma once

#include <yaml-cpp/yaml.h>

#include <string>
#include <vector>

#include "opac/sim/task_spec.hpp"

namespace opac {
namespace spec {

// A node of the spec and the file it came from, for messages.
struct Node {
  YAML::Node yaml;
  const std::string* file = nullptr;

  int line() const { return yaml.Mark().line >= 0 ? yaml.Mark().line + 1 : 0; }
  bool has(const std::string& key) const { return yaml.IsMap() && yaml[key].IsDefined() && !yaml[key].IsNull(); }
  Node operator[](const std::string& key) const { return Node{yaml[key], file}; }
  Node at(size_t i) const { return Node{yaml[i], file}; }
  size_t size() const { return yaml.size(); }
  bool is_map() const { return yaml.IsMap(); }
  bool is_sequence() const { return yaml.IsSequence(); }
  bool is_scalar() const { return yaml.IsScalar(); }
};

// What messages call a spec's file: `file`, or "<task spec>" for a spec
// given as text.
std::string file_label(const std::string& file);

// The root of a spec's YAML; `file` (kept by reference: it must outlive the
// node) names it in messages. Throws TaskSpecError "<file>:<line>: not YAML:
// ..." when the text is not YAML.
Node load(const std::string& text, const std::string& file);

// Throws TaskSpecError "<file>:<line>: <message>".
[[noreturn]] void fail(const Node& at, const std::string& message);

// The value of `key` (required unless a default is given); each throws
// naming the key and the line when the value is missing or of another type.
Node require(const Node& map, const std::string& key);
std::string get_string(const Node& map, const std::string& key);
std::string get_string(const Node& map, const std::string& key, const std::string& fallback);
double get_number(const Node& map, const std::string& key);
double get_number(const Node& map, const std::string& key, double fallback);
int get_int(const Node& map, const std::string& key, int fallback);
bool get_bool(const Node& map, const std::string& key, bool fallback);
// A scalar read by the settings' one parser (opac/util/settings.hpp):
// numbers (finite ones: NaN and infinity are refused), integers, booleans.
double as_number(const Node& value, const std::string& what);
int as_int(const Node& value, const std::string& what);
std::string as_string(const Node& value, const std::string& what);
// A sequence of n numbers (n = 0: any length).
std::vector<double> get_numbers(const Node& map, const std::string& key, size_t n);
// `all`, a name, or a list of names.
struct NameList {
  bool all = false;
  std::vector<std::string> names;
};
NameList get_names(const Node& map, const std::string& key);

// Refuses keys of `map` outside `known` ("unknown key 'x' in <what> (keys:
// ...)"): a misspelt key is an error, not a silent default.
void check_keys(const Node& map, const std::vector<std::string>& known, const std::string& what);

// "a, b, c" (at most `limit` names, then "...").
std::string join(const std::vector<std::string>& names, size_t limit = 40);

}  // namespace spec
}  // namespace opac
