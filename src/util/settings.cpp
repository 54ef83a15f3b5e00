#include "opac/util/settings.hpp"

#include <cmath>
#include <sstream>

namespace opac {

std::string trim_setting_text(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\"'");
  const auto e = s.find_last_not_of(" \t\"'");
  return b == std::string::npos ? "" : s.substr(b, e - b + 1);
}

bool parse_setting_bool(const std::string& text) {
  const std::string v = trim_setting_text(text);
  if (v == "true" || v == "True" || v == "1" || v == "yes") return true;
  if (v == "false" || v == "False" || v == "0" || v == "no") return false;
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

std::vector<long long> parse_setting_integer_list(const std::string& text) {
  std::string v = trim_setting_text(text);
  if (!v.empty() && v.front() == '[') v.erase(0, 1);
  if (!v.empty() && v.back() == ']') v.pop_back();
  std::vector<long long> out;
  std::stringstream in(v);
  std::string item;
  try {
    while (std::getline(in, item, ',')) out.push_back(parse_setting_integer(item));
  } catch (const SettingParseError&) {
    throw SettingParseError("a list of integers");
  }
  if (out.empty()) throw SettingParseError("a list of integers");
  return out;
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
