#include "spec_yaml.hpp"

#include <algorithm>
#include <climits>
#include <cmath>

#include "opac/util/settings.hpp"

namespace opac {
namespace spec {

std::string file_label(const std::string& file) { return file.empty() ? std::string("<task spec>") : file; }

Node load(const std::string& text, const std::string& file) {
  try {
    return Node{YAML::Load(text), &file};
  } catch (const YAML::Exception& e) {
    throw TaskSpecError(file_label(file) + ":" + std::to_string(e.mark.line + 1) + ": not YAML: " + e.msg);
  }
}

void fail(const Node& at, const std::string& message) {
  std::string where = file_label(at.file != nullptr ? *at.file : std::string());
  if (at.line() > 0) where += ":" + std::to_string(at.line());
  throw TaskSpecError(where + ": " + message);
}

Node require(const Node& map, const std::string& key) {
  if (!map.is_map()) fail(map, "expected a map with '" + key + "'");
  if (!map.has(key)) fail(map, "'" + key + "' is missing");
  return map[key];
}

std::string as_string(const Node& value, const std::string& what) {
  if (!value.is_scalar()) fail(value, what + " must be a string");
  return value.yaml.as<std::string>();
}

double as_number(const Node& value, const std::string& what) {
  if (!value.is_scalar()) fail(value, what + " must be a number");
  const std::string text = value.yaml.as<std::string>();
  double x = 0;
  try {
    x = parse_setting_number(text);
  } catch (const SettingParseError&) {
    fail(value, what + " must be a number, got '" + text + "'");
  }
  // No number of a spec means NaN or infinity (null is how a bound is left out).
  if (!std::isfinite(x)) fail(value, what + " must be a finite number, got '" + text + "'");
  return x;
}

int as_int(const Node& value, const std::string& what) {
  long long x = 0;
  try {
    if (!value.is_scalar()) throw SettingParseError("an integer");
    x = parse_setting_integer(value.yaml.as<std::string>());
  } catch (const SettingParseError&) {
    fail(value, what + " must be an integer");
  }
  if (x < INT_MIN || x > INT_MAX) fail(value, what + " must be an integer of at most 9 digits");
  return static_cast<int>(x);
}

std::string get_string(const Node& map, const std::string& key) { return as_string(require(map, key), "'" + key + "'"); }
std::string get_string(const Node& map, const std::string& key, const std::string& fallback) {
  return map.has(key) ? get_string(map, key) : fallback;
}
double get_number(const Node& map, const std::string& key) { return as_number(require(map, key), "'" + key + "'"); }
double get_number(const Node& map, const std::string& key, double fallback) {
  return map.has(key) ? get_number(map, key) : fallback;
}
int get_int(const Node& map, const std::string& key, int fallback) {
  return map.has(key) ? as_int(map[key], "'" + key + "'") : fallback;
}
bool get_bool(const Node& map, const std::string& key, bool fallback) {
  if (!map.has(key)) return fallback;
  const Node v = map[key];
  try {
    if (!v.is_scalar()) throw SettingParseError("true or false");
    return parse_setting_bool(v.yaml.as<std::string>());
  } catch (const SettingParseError&) {
    fail(v, "'" + key + "' must be true or false");
  }
}

std::vector<double> get_numbers(const Node& map, const std::string& key, size_t n) {
  const Node v = require(map, key);
  if (!v.is_sequence() || (n > 0 && v.size() != n)) {
    fail(v, "'" + key + "' must be a list of " + (n > 0 ? std::to_string(n) + " " : std::string()) + "numbers");
  }
  std::vector<double> out;
  for (size_t i = 0; i < v.size(); ++i) out.push_back(as_number(v.at(i), "'" + key + "'[" + std::to_string(i) + "]"));
  return out;
}

NameList get_names(const Node& map, const std::string& key) {
  const Node v = require(map, key);
  NameList out;
  if (v.is_scalar()) {
    const std::string s = v.yaml.as<std::string>();
    if (s == "all") {
      out.all = true;
    } else {
      out.names.push_back(s);
    }
    return out;
  }
  if (!v.is_sequence() || v.size() == 0) fail(v, "'" + key + "' must be all, a name, or a list of names");
  for (size_t i = 0; i < v.size(); ++i) {
    out.names.push_back(as_string(v.at(i), "'" + key + "'[" + std::to_string(i) + "]"));
  }
  return out;
}

void check_keys(const Node& map, const std::vector<std::string>& known, const std::string& what) {
  if (!map.is_map()) fail(map, what + " must be a map");
  for (const auto& kv : map.yaml) {
    const std::string key = kv.first.as<std::string>();
    if (std::find(known.begin(), known.end(), key) == known.end()) {
      fail(Node{kv.first, map.file}, "unknown key '" + key + "' in " + what + " (keys: " + join(known) + ")");
    }
  }
}

std::string join(const std::vector<std::string>& names, size_t limit) {
  std::string s;
  for (size_t i = 0; i < names.size() && i < limit; ++i) s += (i == 0 ? "" : ", ") + names[i];
  if (names.size() > limit) s += ", ... (" + std::to_string(names.size()) + " in all)";
  return s.empty() ? "none" : s;
}

}  // namespace spec
}  // namespace opac
