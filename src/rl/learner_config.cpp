#include "opac/rl/learner_config.hpp"

#include <climits>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <stdexcept>

namespace opac {
namespace {

void require(bool ok, const std::string& field, const std::string& why) {
  if (!ok) throw std::invalid_argument("learner config: " + field + " " + why);
}

bool finite(double x) { return std::isfinite(x); }

}  // namespace

std::string to_string(ActorKind kind) { return kind == ActorKind::kGaussian ? "gaussian" : "deterministic"; }
std::string to_string(PolicyCritics critics) { return critics == PolicyCritics::kFirst ? "first" : "min"; }

void LearnerConfig::validate() const {
  require(obs_dim > 0, "obs_dim", "must be positive, got " + std::to_string(obs_dim));
  require(act_dim > 0, "act_dim", "must be positive, got " + std::to_string(act_dim));
  require(!hidden.empty(), "hidden", "needs at least one hidden layer");
  for (size_t i = 0; i < hidden.size(); ++i) {
    require(hidden[i] > 0, "hidden[" + std::to_string(i) + "]", "must be positive, got " + std::to_string(hidden[i]));
  }
  require(num_critics >= 1 && num_critics <= 3, "num_critics", "must be 1, 2 or 3, got " + std::to_string(num_critics));
  try {
    check_target_rule(target_rule, num_critics);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("learner config: ") + e.what());
  }
  require(finite(target_noise) && target_noise >= 0, "target_noise", "must be >= 0");
  require(finite(target_noise_clip) && target_noise_clip >= 0, "target_noise_clip", "must be >= 0");
  require(policy_delay >= 1, "policy_delay", "must be at least 1, got " + std::to_string(policy_delay));
  require(!(entropy && actor_kind == ActorKind::kDeterministic), "entropy",
          "needs the gaussian actor (a deterministic actor has no log-probability)");
  require(finite(exploration_noise) && exploration_noise >= 0, "exploration_noise", "must be >= 0");
  require(finite(gamma) && gamma >= 0 && gamma <= 1, "gamma", "must be in [0, 1]");
  require(finite(tau) && tau > 0 && tau <= 1, "tau", "must be in (0, 1]");
  require(finite(critic_lr) && critic_lr > 0, "critic_lr", "must be positive");
  require(finite(actor_lr) && actor_lr > 0, "actor_lr", "must be positive");
  require(finite(alpha_lr) && alpha_lr > 0, "alpha_lr", "must be positive");
  require(finite(adam_beta1) && adam_beta1 >= 0 && adam_beta1 < 1, "adam_beta1", "must be in [0, 1)");
  require(finite(adam_beta2) && adam_beta2 >= 0 && adam_beta2 < 1, "adam_beta2", "must be in [0, 1)");
  require(finite(adam_epsilon) && adam_epsilon > 0, "adam_epsilon", "must be positive");
  require(batch_size > 0, "batch_size", "must be positive, got " + std::to_string(batch_size));
  require(finite(initial_log_alpha), "initial_log_alpha", "must be finite");
  require(finite(target_entropy), "target_entropy", "must be finite");
  require(threads >= 1 && threads <= 64, "threads", "must be in [1, 64], got " + std::to_string(threads));
  require(threads <= batch_size, "threads", "must not exceed batch_size");
  require(finite(log_std_min) && finite(log_std_max) && log_std_min < log_std_max, "log_std_min",
          "must be finite and below log_std_max");
}

std::vector<std::string> LearnerConfig::preset_names() { return {"opac_mean", "opac_median", "sac", "td3"}; }

LearnerConfig LearnerConfig::preset_config(const std::string& name, int obs_dim, int act_dim) {
  LearnerConfig c;
  c.preset = name;
  c.obs_dim = obs_dim;
  c.act_dim = act_dim;
  c.target_entropy = -static_cast<double>(act_dim);
  if (name == "opac_mean" || name == "opac_median") {
    c.num_critics = 3;
    c.target_rule = name == "opac_mean" ? TargetRule::kMeanOfSmallerTwo : TargetRule::kMedian;
    c.actor_kind = ActorKind::kGaussian;
    c.actor_target = true;
    c.target_noise = 0.2;
    c.target_noise_clip = 0.5;
    c.policy_delay = 2;
    c.entropy = true;
    c.policy_critics = PolicyCritics::kFirst;
  } else if (name == "sac") {
    c.num_critics = 2;
    c.target_rule = TargetRule::kMin;
    c.actor_kind = ActorKind::kGaussian;
    c.actor_target = false;
    c.target_noise = 0.0;
    c.target_noise_clip = 0.0;
    c.policy_delay = 1;
    c.entropy = true;
    c.policy_critics = PolicyCritics::kMin;
  } else if (name == "td3") {
    c.num_critics = 2;
    c.target_rule = TargetRule::kMin;
    c.actor_kind = ActorKind::kDeterministic;
    c.actor_target = true;
    c.target_noise = 0.2;
    c.target_noise_clip = 0.5;
    c.policy_delay = 2;
    c.entropy = false;
    c.policy_critics = PolicyCritics::kFirst;
  } else {
    throw std::invalid_argument("learner config: preset '" + name + "' is unknown (opac_mean, opac_median, sac, td3)");
  }
  return c;
}

std::string LearnerConfig::to_yaml() const {
  std::ostringstream o;
  o.precision(17);
  o << "preset: " << preset << "\n";
  o << "obs_dim: " << obs_dim << "\n";
  o << "act_dim: " << act_dim << "\n";
  o << "hidden: [";
  for (size_t i = 0; i < hidden.size(); ++i) o << (i ? ", " : "") << hidden[i];
  o << "]\n";
  o << "num_critics: " << num_critics << "\n";
  o << "target_rule: " << to_string(target_rule) << "\n";
  o << "actor_kind: " << to_string(actor_kind) << "\n";
  o << "actor_target: " << (actor_target ? "true" : "false") << "\n";
  o << "target_noise: " << target_noise << "\n";
  o << "target_noise_clip: " << target_noise_clip << "\n";
  o << "policy_delay: " << policy_delay << "\n";
  o << "entropy: " << (entropy ? "true" : "false") << "\n";
  o << "policy_critics: " << to_string(policy_critics) << "\n";
  o << "exploration_noise: " << exploration_noise << "\n";
  o << "gamma: " << gamma << "\n";
  o << "tau: " << tau << "\n";
  o << "critic_lr: " << critic_lr << "\n";
  o << "actor_lr: " << actor_lr << "\n";
  o << "alpha_lr: " << alpha_lr << "\n";
  o << "adam_beta1: " << adam_beta1 << "\n";
  o << "adam_beta2: " << adam_beta2 << "\n";
  o << "adam_epsilon: " << adam_epsilon << "\n";
  o << "batch_size: " << batch_size << "\n";
  o << "initial_log_alpha: " << initial_log_alpha << "\n";
  o << "target_entropy: " << target_entropy << "\n";
  o << "log_std_min: " << log_std_min << "\n";
  o << "log_std_max: " << log_std_max << "\n";
  o << "precision: " << to_string(precision) << "\n";
  o << "seed: " << seed << "\n";
  o << "threads: " << threads << "\n";
  return o.str();
}

}  // namespace opac

namespace opac {
namespace {

[[noreturn]] void bad_value(const std::string& key, const std::string& value, const std::string& expected) {
  throw std::invalid_argument("learner config: " + key + " = '" + value + "' is not " + expected);
}

std::string trimmed(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\"'");
  const auto e = s.find_last_not_of(" \t\"'");
  return b == std::string::npos ? "" : s.substr(b, e - b + 1);
}

double parse_double(const std::string& key, const std::string& text) {
  const std::string v = trimmed(text);
  size_t used = 0;
  double x = 0;
  try {
    x = std::stod(v, &used);
  } catch (const std::exception&) {
    bad_value(key, text, "a number");
  }
  if (used != v.size()) bad_value(key, text, "a number");
  return x;
}

long long parse_integer(const std::string& key, const std::string& text) {
  const std::string v = trimmed(text);
  size_t used = 0;
  long long x = 0;
  try {
    x = std::stoll(v, &used);
  } catch (const std::exception&) {
    bad_value(key, text, "an integer");
  }
  if (used != v.size()) bad_value(key, text, "an integer");
  return x;
}

int parse_int(const std::string& key, const std::string& text) {
  const long long x = parse_integer(key, text);
  if (x < INT32_MIN || x > INT32_MAX) bad_value(key, text, "a 32-bit integer");
  return static_cast<int>(x);
}

bool parse_bool(const std::string& key, const std::string& text) {
  const std::string v = trimmed(text);
  if (v == "true" || v == "True" || v == "1" || v == "yes") return true;
  if (v == "false" || v == "False" || v == "0" || v == "no") return false;
  bad_value(key, text, "true or false");
}

std::vector<int> parse_sizes(const std::string& key, const std::string& text) {
  std::string v = trimmed(text);
  if (!v.empty() && v.front() == '[') v.erase(0, 1);
  if (!v.empty() && v.back() == ']') v.pop_back();
  std::vector<int> sizes;
  std::stringstream in(v);
  std::string item;
  while (std::getline(in, item, ',')) sizes.push_back(parse_int(key, item));
  if (sizes.empty()) bad_value(key, text, "a list of layer sizes");
  return sizes;
}

}  // namespace

std::vector<std::string> LearnerConfig::field_names() {
  return {"hidden",     "num_critics", "target_rule",  "actor_kind",    "actor_target",   "target_noise",
          "target_noise_clip", "policy_delay", "entropy", "policy_critics", "exploration_noise", "gamma",
          "tau",        "critic_lr",   "actor_lr",     "alpha_lr",      "adam_beta1",     "adam_beta2",
          "adam_epsilon", "batch_size", "initial_log_alpha", "target_entropy", "log_std_min", "log_std_max",
          "precision",  "seed",        "threads"};
}

void LearnerConfig::set(const std::string& key, const std::string& value) {
  if (key == "hidden") {
    hidden = parse_sizes(key, value);
  } else if (key == "num_critics") {
    num_critics = parse_int(key, value);
  } else if (key == "target_rule") {
    target_rule = target_rule_from_string(trimmed(value));
  } else if (key == "actor_kind") {
    const std::string v = trimmed(value);
    if (v != "gaussian" && v != "deterministic") bad_value(key, value, "gaussian or deterministic");
    actor_kind = v == "gaussian" ? ActorKind::kGaussian : ActorKind::kDeterministic;
  } else if (key == "actor_target") {
    actor_target = parse_bool(key, value);
  } else if (key == "target_noise") {
    target_noise = parse_double(key, value);
  } else if (key == "target_noise_clip") {
    target_noise_clip = parse_double(key, value);
  } else if (key == "policy_delay") {
    policy_delay = parse_int(key, value);
  } else if (key == "entropy") {
    entropy = parse_bool(key, value);
  } else if (key == "policy_critics") {
    const std::string v = trimmed(value);
    if (v != "first" && v != "min") bad_value(key, value, "first or min");
    policy_critics = v == "first" ? PolicyCritics::kFirst : PolicyCritics::kMin;
  } else if (key == "exploration_noise") {
    exploration_noise = parse_double(key, value);
  } else if (key == "gamma") {
    gamma = parse_double(key, value);
  } else if (key == "tau") {
    tau = parse_double(key, value);
  } else if (key == "critic_lr") {
    critic_lr = parse_double(key, value);
  } else if (key == "actor_lr") {
    actor_lr = parse_double(key, value);
  } else if (key == "alpha_lr") {
    alpha_lr = parse_double(key, value);
  } else if (key == "adam_beta1") {
    adam_beta1 = parse_double(key, value);
  } else if (key == "adam_beta2") {
    adam_beta2 = parse_double(key, value);
  } else if (key == "adam_epsilon") {
    adam_epsilon = parse_double(key, value);
  } else if (key == "batch_size") {
    batch_size = parse_int(key, value);
  } else if (key == "initial_log_alpha") {
    initial_log_alpha = parse_double(key, value);
  } else if (key == "target_entropy") {
    target_entropy = parse_double(key, value);
  } else if (key == "log_std_min") {
    log_std_min = parse_double(key, value);
  } else if (key == "log_std_max") {
    log_std_max = parse_double(key, value);
  } else if (key == "precision") {
    const std::string v = trimmed(value);
    if (v != "fp32" && v != "bf16") bad_value(key, value, "fp32 or bf16");
    precision = precision_from_string(v);
  } else if (key == "seed") {
    const long long s = parse_integer(key, value);
    if (s < 0) bad_value(key, value, "a non-negative integer");
    seed = static_cast<uint64_t>(s);
  } else if (key == "threads") {
    threads = parse_int(key, value);
  } else {
    throw std::invalid_argument("learner config: unknown field '" + key + "'");
  }
}

}  // namespace opac
