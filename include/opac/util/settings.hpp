// One description per setting. A configuration struct (LearnerConfig,
// TrainerConfig, the sim node's SimNodeConfig) lists each of its settings
// once, as a Setting: its name, the member it lives in, how its text is read
// (the one parser below: booleans, integers, numbers, lists, choices), the
// range it must lie in, and its help. Everything else comes from that list:
//   set()        --set key=value, ROS parameters, config.yaml lines
//   validate()   the range of every setting (cross-setting rules stay with
//                the struct)
//   to_yaml()    config.yaml and checkpoints' run state
//   names()      the known names, for error messages
//   markdown()   the tables of the docs (a test holds them equal)
#pragma once

#include <algorithm>
#include <climits>
#include <cstdint>
#include <functional>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "opac/util/printable.hpp"

namespace opac {

// ---------------------------------------------------------------------------
// The one parser of setting text. Each throws SettingParseError, whose what()
// is what the text should have been ("true or false", "an integer").
// ---------------------------------------------------------------------------
// Significant digits that print a double so that it reads back exactly
// (config.yaml's learner settings, which a resumed run re-reads).
constexpr int kRoundTripDigits = std::numeric_limits<double>::max_digits10;

struct SettingParseError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

// Without surrounding spaces, tabs and quotes.
std::string trim_setting_text(const std::string& text);
// true/True/yes/1 and false/False/no/0.
bool parse_setting_bool(const std::string& text);
long long parse_setting_integer(const std::string& text);
double parse_setting_number(const std::string& text);
// "256,256" or "[256, 256]".
std::vector<long long> parse_setting_integer_list(const std::string& text);
// "0.1,0.2" or "[0.1, 0.2]": finite numbers.
std::vector<double> parse_setting_number_list(const std::string& text);
// "a,b" or "[a, b]": each item trimmed; at least one.
std::vector<std::string> parse_setting_text_list(const std::string& text);

// The "key: value" lines of a settings text (config.yaml's sections, a
// checkpoint's learner settings): each line's key and its value without the
// spaces after the colon, in order. Lines without a colon, empty lines and
// "#" comments are skipped; `indent` spaces are taken off each line first
// (a line with fewer is skipped).
std::vector<std::pair<std::string, std::string>> read_setting_lines(const std::string& text, size_t indent = 0);

// A closed or open interval of numbers, for a range check and its message.
struct NumberRange {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;
  bool hi_open = false;

  static NumberRange any() { return {}; }
  static NumberRange positive() { return {0.0, std::numeric_limits<double>::infinity(), true, false}; }
  static NumberRange at_least(double lo) { return {lo, std::numeric_limits<double>::infinity(), false, false}; }
  static NumberRange closed(double lo, double hi) { return {lo, hi, false, false}; }
  static NumberRange half_open(double lo, double hi) { return {lo, hi, false, true}; }   // [lo, hi)
  static NumberRange open_closed(double lo, double hi) { return {lo, hi, true, false}; }  // (lo, hi]

  bool contains(double x) const;
  // "a finite number > 0", "a number in [0, 1)", ...
  std::string describe() const;
};

std::string describe_integer_range(long long lo, long long hi);

template <typename Config>
struct Setting {
  std::string name;
  std::string kind;  // how its text reads, for the docs: "integer", "number", "true or false", ...
  std::string help;
  std::function<std::string(const Config&, int precision)> get;  // its text, as config.yaml writes it
  std::function<void(Config&, const std::string&)> set;          // throws SettingParseError
  std::function<std::string(const Config&)> check;               // "" when in range, else why not
  bool json_text = false;  // a JSON string (text, a named choice), else the text is JSON as it is
};

// A JSON string of `text`: quotes, backslashes and control bytes escaped.
std::string json_quote(const std::string& text);

template <typename Config>
class SettingTable {
 public:
  // `what` prefixes every error ("learner config"), `key_prefix` each name
  // in one ("~" for a node's private parameters); `precision`: significant
  // digits of numbers in to_yaml.
  SettingTable(std::string what, int precision, std::vector<Setting<Config>> settings, std::string key_prefix = "")
      : what_(std::move(what)), key_prefix_(std::move(key_prefix)), precision_(precision),
        settings_(std::move(settings)) {}

  const std::vector<Setting<Config>>& settings() const { return settings_; }

  const Setting<Config>* find(const std::string& name) const {
    for (const auto& s : settings_) {
      if (s.name == name) return &s;
    }
    return nullptr;
  }

  std::vector<std::string> names() const {
    std::vector<std::string> out;
    for (const auto& s : settings_) out.push_back(s.name);
    return out;
  }

  // Sets `key` from its text; unknown keys and bad text throw
  // std::invalid_argument naming the key and the value, and change nothing.
  void set(Config& config, const std::string& key, const std::string& value) const {
    // Key and value are quoted as printable text: they may come from a
    // damaged file.
    const Setting<Config>* s = find(key);
    if (s == nullptr) {
      std::string known;
      for (const auto& n : names()) known += (known.empty() ? "" : ", ") + n;
      throw std::invalid_argument(what_ + ": unknown field '" + key_prefix_ + printable(key) + "' (known: " + known +
                                  ")");
    }
    try {
      s->set(config, value);
    } catch (const SettingParseError& e) {
      throw std::invalid_argument(what_ + ": " + key_prefix_ + key + " = '" + printable(value) + "' is not " +
                                  e.what());
    }
  }

  // Throws std::invalid_argument for the first setting out of its range.
  void validate(const Config& config) const {
    for (const auto& s : settings_) {
      const std::string why = s.check(config);
      if (!why.empty()) throw std::invalid_argument(what_ + ": " + key_prefix_ + s.name + " " + why);
    }
  }

  std::string text(const Config& config, const std::string& key) const { return find(key)->get(config, precision_); }

  // "key: value" lines of every setting.
  std::string to_yaml(const Config& config) const {
    std::string out;
    for (const auto& s : settings_) out += s.name + ": " + s.get(config, precision_) + "\n";
    return out;
  }

  // The members of a JSON object, every setting typed: numbers, booleans,
  // lists, and strings for text and named choices ("\"a\": 1, \"b\": true").
  std::string json_members(const Config& config) const {
    std::string out;
    for (const auto& s : settings_) {
      std::string v = s.get(config, precision_);
      if (s.json_text) {
        if (v.size() >= 2 && v.front() == '"' && v.back() == '"') v = v.substr(1, v.size() - 2);
        v = json_quote(v);
      }
      out += (out.empty() ? "" : ", ") + json_quote(s.name) + ": " + v;
    }
    return out;
  }

 private:
  std::string what_;
  std::string key_prefix_;
  int precision_;
  std::vector<Setting<Config>> settings_;
};

// A Markdown table of settings: name, then one column of values per
// configuration in `columns` (header, config), then kind and help.
template <typename Config>
std::string settings_markdown(const SettingTable<Config>& table,
                              const std::vector<std::pair<std::string, Config>>& columns,
                              const std::vector<std::string>& leave_out = {}) {
  std::string out = "| setting |";
  std::string rule = "|---|";
  for (const auto& c : columns) {
    out += " " + c.first + " |";
    rule += "---|";
  }
  out += " accepts | what it is |\n" + rule + "---|---|\n";
  for (const auto& s : table.settings()) {
    bool skip = false;
    for (const auto& l : leave_out) skip = skip || l == s.name;
    if (skip) continue;
    out += "| `" + s.name + "` |";
    for (const auto& c : columns) {
      const std::string v = s.get(c.second, 6);
      out += " " + (v.empty() || v == "\"\"" ? std::string("\"\"") : "`" + v + "`") + " |";
    }
    out += " " + s.kind + " | " + s.help + " |\n";
  }
  return out;
}

// ---------------------------------------------------------------------------
// Building settings from members
// ---------------------------------------------------------------------------
namespace setting_detail {
std::string number_text(double x, int precision);
}  // namespace setting_detail

template <typename Config, typename T>
Setting<Config> integer_setting(std::string name, T Config::*member, long long lo, long long hi, std::string help) {
  static_assert(std::is_integral<T>::value, "integer_setting needs an integer member");
  // No more than the member holds: a value beyond it would wrap.
  const long long type_hi = static_cast<long long>(
      std::min<unsigned long long>(static_cast<unsigned long long>(std::numeric_limits<T>::max()), LLONG_MAX));
  const std::string kind = describe_integer_range(lo, hi);
  hi = std::min(hi, type_hi);
  return {name,
          kind,
          std::move(help),
          [member](const Config& c, int) { return std::to_string(c.*member); },
          [member, lo, hi](Config& c, const std::string& text) {
            const long long x = parse_setting_integer(text);
            if (x < lo || x > hi) throw SettingParseError(describe_integer_range(lo, hi));
            c.*member = static_cast<T>(x);
          },
          [member, lo, hi](const Config& c) -> std::string {
            const long long x = static_cast<long long>(c.*member);
            if (x >= lo && x <= hi) return "";
            return "must be " + describe_integer_range(lo, hi) + ", got " + std::to_string(c.*member);
          }};
}

template <typename Config>
Setting<Config> number_setting(std::string name, double Config::*member, NumberRange range, std::string help) {
  return {name,
          range.describe(),
          std::move(help),
          [member](const Config& c, int precision) { return setting_detail::number_text(c.*member, precision); },
          [member, range](Config& c, const std::string& text) {
            const double x = parse_setting_number(text);
            if (!range.contains(x)) throw SettingParseError(range.describe());
            c.*member = x;
          },
          [member, range](const Config& c) -> std::string {
            if (range.contains(c.*member)) return "";
            return "must be " + range.describe() + ", got " + setting_detail::number_text(c.*member, kRoundTripDigits);
          }};
}

template <typename Config>
Setting<Config> bool_setting(std::string name, bool Config::*member, std::string help) {
  return {name,
          "true or false",
          std::move(help),
          [member](const Config& c, int) { return std::string(c.*member ? "true" : "false"); },
          [member](Config& c, const std::string& text) { c.*member = parse_setting_bool(text); },
          [](const Config&) { return std::string(); }};
}

// One of named values: `choices` maps each name to its value.
template <typename Config, typename T>
Setting<Config> choice_setting(std::string name, T Config::*member, std::vector<std::pair<std::string, T>> choices,
                               std::string help) {
  std::string kind;
  for (size_t i = 0; i < choices.size(); ++i) {
    kind += (i == 0 ? "" : i + 1 == choices.size() ? " or " : ", ") + choices[i].first;
  }
  return {name,
          kind,
          std::move(help),
          [member, choices](const Config& c, int) {
            for (const auto& ch : choices) {
              if (ch.second == c.*member) return ch.first;
            }
            return std::string("?");
          },
          [member, choices, kind](Config& c, const std::string& text) {
            const std::string v = trim_setting_text(text);
            for (const auto& ch : choices) {
              if (ch.first == v) {
                c.*member = ch.second;
                return;
              }
            }
            throw SettingParseError(kind);
          },
          [](const Config&) { return std::string(); },
          true};
}

// A list of integers, each at least `lo`, at least one.
template <typename Config>
Setting<Config> integer_list_setting(std::string name, std::vector<int> Config::*member, long long lo,
                                     std::string help) {
  const std::string kind = "a list of integers >= " + std::to_string(lo);
  return {name,
          kind,
          std::move(help),
          [member](const Config& c, int) {
            std::string out = "[";
            for (size_t i = 0; i < (c.*member).size(); ++i) out += (i ? ", " : "") + std::to_string((c.*member)[i]);
            return out + "]";
          },
          [member, lo, kind](Config& c, const std::string& text) {
            std::vector<int> out;
            for (long long x : parse_setting_integer_list(text)) {
              if (x < lo || x > INT32_MAX) throw SettingParseError(kind);
              out.push_back(static_cast<int>(x));
            }
            c.*member = out;
          },
          [member, lo](const Config& c) -> std::string {
            if ((c.*member).empty()) return "needs at least one entry";
            for (size_t i = 0; i < (c.*member).size(); ++i) {
              if ((c.*member)[i] < lo) {
                return "[" + std::to_string(i) + "] must be >= " + std::to_string(lo) + ", got " +
                       std::to_string((c.*member)[i]);
              }
            }
            return "";
          }};
}

// Free text; `quoted`: config.yaml writes it in double quotes (a path that
// may be empty), and set() takes it with or without them.
template <typename Config>
Setting<Config> text_setting(std::string name, std::string Config::*member, bool quoted, std::string help) {
  return {name,
          "text",
          std::move(help),
          [member, quoted](const Config& c, int) { return quoted ? "\"" + c.*member + "\"" : c.*member; },
          [member](Config& c, const std::string& text) {
            c.*member = text.size() >= 2 && text.front() == '"' && text.back() == '"' ? text.substr(1, text.size() - 2)
                                                                                     : text;
          },
          [](const Config&) { return std::string(); },
          true};
}

// A list of numbers, each in `range`, at least one.
template <typename Config>
Setting<Config> number_list_setting(std::string name, std::vector<double> Config::*member, NumberRange range,
                                    std::string help) {
  const std::string kind = "a list of numbers";
  return {name,
          kind,
          std::move(help),
          [member](const Config& c, int precision) {
            std::string out = "[";
            for (size_t i = 0; i < (c.*member).size(); ++i) {
              out += (i ? ", " : "") + setting_detail::number_text((c.*member)[i], precision);
            }
            return out + "]";
          },
          [member, range](Config& c, const std::string& text) {
            const std::vector<double> v = parse_setting_number_list(text);
            for (double x : v) {
              if (!range.contains(x)) throw SettingParseError("a list of numbers, each " + range.describe());
            }
            c.*member = v;
          },
          [](const Config&) { return std::string(); }};
}

// A list of text items ("[a, b]"); empty by default.
template <typename Config>
Setting<Config> text_list_setting(std::string name, std::vector<std::string> Config::*member, std::string help) {
  return {name,
          "a list of names",
          std::move(help),
          [member](const Config& c, int) {
            std::string out = "[";
            for (size_t i = 0; i < (c.*member).size(); ++i) out += (i ? ", " : "") + json_quote((c.*member)[i]);
            return out + "]";
          },
          [member](Config& c, const std::string& text) { c.*member = parse_setting_text_list(text); },
          [](const Config&) { return std::string(); }};
}

}  // namespace opac
