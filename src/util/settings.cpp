#include "opac/util/settings.hpp"

#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

namespace opac {

std::string trim_setting_text(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\"'");
  const auto e = s.find_last_not_of(" \t\"'");
  return b == std::string::npos ? "" : s.substr(b, e - b + 1);
}

namespace {

// The items of "a,b" or "[a, b]", untrimmed.
std::vector<std::string> list_items(const std::string& text) {
  std::string v = trim_setting_text(text);
  if (!v.empty() && v.front() == '[') v.erase(0, 1);
  if (!v.empty() && v.back() == ']') v.pop_back();
  std::vector<std::string> out;
  std::stringstream in(v);
  for (std::string item; std::getline(in, item, ',');) out.push_back(item);
  if (!v.empty() && v.back() == ',') out.emplace_back();  // "a," ends in an empty item, which no list takes
  return out;
}

}  // namespace

bool parse_setting_bool(const std::string& text) {
  const std::string v = trim_setting_text(text);
  // YAML's words for the two (as yaml-cpp reads a spec's), and 1 and 0.
  for (const char* yes : {"true", "True", "TRUE", "yes", "Yes", "YES", "y", "Y", "on", "On", "ON", "1"}) {
    if (v == yes) return true;
  }
  for (const char* no : {"false", "False", "FALSE", "no", "No", "NO", "n", "N", "off", "Off", "OFF", "0"}) {
    if (v == no) return false;
  }
  throw SettingParseError("true or false");
}

long long parse_setting_integer(const std::string& text) {
  const std::string v = trim_setting_text(text);
  size_t used = 0;
  long long x = 0;
  try {
    x = std::stoll(v, &used);
  } catch (const std::exception&) {
    throw SettingParseError("an integer");
  }
  if (used != v.size()) throw SettingParseError("an integer");
  return x;
}

double parse_setting_number(const std::string& text) {
  const std::string v = trim_setting_text(text);
  // YAML's spellings of infinity and NaN (a range check refuses them later).
  for (const char* inf : {".inf", ".Inf", ".INF", "+.inf", "+.Inf", "+.INF"}) {
    if (v == inf) return std::numeric_limits<double>::infinity();
  }
  for (const char* inf : {"-.inf", "-.Inf", "-.INF"}) {
    if (v == inf) return -std::numeric_limits<double>::infinity();
  }
  for (const char* nan : {".nan", ".NaN", ".NAN"}) {
    if (v == nan) return std::numeric_limits<double>::quiet_NaN();
  }
  size_t used = 0;
  double x = 0;
  try {
    x = std::stod(v, &used);
  } catch (const std::exception&) {
    throw SettingParseError("a number");
  }
  if (used != v.size()) throw SettingParseError("a number");
  return x;
}

namespace {

// Each item of a list read by `parse_item`; at least one. Throws
// SettingParseError `what` for an item that does not read or no item.
template <typename T, typename Parse>
std::vector<T> parse_list(const std::string& text, Parse parse_item, const char* what) {
  std::vector<T> out;
  try {
    for (const std::string& item : list_items(text)) out.push_back(parse_item(item));
  } catch (const SettingParseError&) {
    throw SettingParseError(what);
  }
  if (out.empty()) throw SettingParseError(what);
  return out;
}

}  // namespace

std::vector<long long> parse_setting_integer_list(const std::string& text) {
  return parse_list<long long>(text, parse_setting_integer, "a list of integers");
}

std::vector<double> parse_setting_number_list(const std::string& text) {
  return parse_list<double>(text, parse_setting_number, "a list of numbers");
}

std::vector<std::string> parse_setting_text_list(const std::string& text) {
  return parse_list<std::string>(
      text,
      [](const std::string& item) {
        const std::string v = trim_setting_text(item);
        if (v.empty()) throw SettingParseError("a name");
        return v;
      },
      "a list of names, none empty");
}

std::vector<std::pair<std::string, std::string>> read_setting_lines(const std::string& text, size_t indent) {
  std::vector<std::pair<std::string, std::string>> out;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    if (line.size() < indent || line.find_first_not_of(' ') < indent) continue;
    line.erase(0, indent);
    if (line.empty() || line[0] == '#') continue;
    const auto colon = line.find(':');
    if (colon == std::string::npos) continue;
    std::string value = line.substr(colon + 1);
    while (!value.empty() && value.front() == ' ') value.erase(value.begin());
    out.emplace_back(line.substr(0, colon), value);
  }
  return out;
}

std::string json_quote(const std::string& text) {
  std::string out = "\"";
  for (const unsigned char c : text) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += static_cast<char>(c);
    } else if (c < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else {
      out += static_cast<char>(c);
    }
  }
  return out + "\"";
}

namespace setting_detail {

std::string number_text(double x, int precision) {
  std::ostringstream o;
  o.precision(precision);
  o << x;
  return o.str();
}

}  // namespace setting_detail

bool NumberRange::contains(double x) const {
  if (!std::isfinite(x)) return false;
  if (lo_open ? !(x > lo) : !(x >= lo)) return false;
  return hi_open ? x < hi : x <= hi;
}

std::string NumberRange::describe() const {
  const bool has_lo = std::isfinite(lo), has_hi = std::isfinite(hi);
  const auto num = [](double x) { return setting_detail::number_text(x, 6); };
  if (!has_lo && !has_hi) return "a finite number";
  if (!has_hi) return std::string("a finite number ") + (lo_open ? "> " : ">= ") + num(lo);
  if (!has_lo) return std::string("a finite number ") + (hi_open ? "< " : "<= ") + num(hi);
  return std::string("a number in ") + (lo_open ? "(" : "[") + num(lo) + ", " + num(hi) + (hi_open ? ")" : "]");
}

std::string describe_integer_range(long long lo, long long hi) {
  if (hi == LLONG_MAX) return "an integer >= " + std::to_string(lo);
  return "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
}

}  // namespace opac
