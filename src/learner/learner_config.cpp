#include "opac/learner/learner_config.hpp"

#include <climits>
#include <sstream>
#include <stdexcept>

#include "opac/util/printable.hpp"
#include "opac/util/settings.hpp"

namespace opac {
namespace {

void require(bool ok, const std::string& field, const std::string& why) {
  if (!ok) throw std::invalid_argument("learner config: " + field + " " + why);
}

}  // namespace


namespace {

// Every precision of the networks' products, by one name: where bf16 runs,
// and which layers stay in fp32 under it.
struct PrecisionVariant {
  const char* name;
  Precision precision;
  bool first_layer, critic_output;
};
const PrecisionVariant kPrecisionVariants[] = {
    {"fp32", Precision::kFp32, false, false},
    {"bf16", Precision::kBf16, false, false},
    {"bf16_fp32_edges", Precision::kBf16, true, true},
    {"bf16_fp32_first_layer", Precision::kBf16, true, false},
    {"bf16_fp32_critic_output", Precision::kBf16, false, true},
};

Setting<LearnerConfig> precision_setting() {
  std::string kind;
  const size_t n = sizeof(kPrecisionVariants) / sizeof(kPrecisionVariants[0]);
  for (size_t i = 0; i < n; ++i) kind += (i == 0 ? "" : i + 1 == n ? " or " : ", ") + std::string(kPrecisionVariants[i].name);
  return {"precision",
          kind,
          "products of the networks: fp32; bf16 (bf16 inputs, float sums; needs AVX512-BF16); bf16_fp32_edges (bf16 "
          "with every network's first layer and the critics' output layer in fp32: the run default where bf16 "
          "runs); bf16_fp32_first_layer, bf16_fp32_critic_output (one of the two)",
          [](const LearnerConfig& c, int) { return precision_name(c); },
          [kind](LearnerConfig& c, const std::string& text) {
            const std::string v = trim_setting_text(text);
            for (const PrecisionVariant& p : kPrecisionVariants) {
              if (v == p.name) {
                c.precision = p.precision;
                c.bf16_fp32_first_layer = p.first_layer;
                c.bf16_fp32_critic_output = p.critic_output;
                return;
              }
            }
            throw SettingParseError(kind);
          },
          [](const LearnerConfig&) { return std::string(); },
          true};
}

}  // namespace

std::string precision_name(const LearnerConfig& c) {
  if (c.precision == Precision::kFp32) return "fp32";
  for (const PrecisionVariant& p : kPrecisionVariants) {
    if (p.precision == c.precision && p.first_layer == c.bf16_fp32_first_layer &&
        p.critic_output == c.bf16_fp32_critic_output) {
      return p.name;
    }
  }
  return "?";
}

const SettingTable<LearnerConfig>& LearnerConfig::settings() {
  using C = LearnerConfig;
  const auto any = NumberRange::any();
  const auto nonneg = NumberRange::at_least(0);
  const auto positive = NumberRange::positive();
  static const SettingTable<C> table(
      "learner config", kRoundTripDigits,
      {
          integer_list_setting("hidden", &C::hidden, 1, "widths of the hidden layers of every network (ReLU)"),
          integer_setting("num_critics", &C::num_critics, 1, 3, "preset: critics in the ensemble"),
          choice_setting("target_rule", &C::target_rule,
                         {{"min", TargetRule::kMin}, {"mean_of_smaller_two", TargetRule::kMeanOfSmallerTwo},
                          {"median", TargetRule::kMedian}},
                         "preset: how the target combines the critics' values (mean_of_smaller_two and median need "
                         "3 critics)"),
          choice_setting("actor_kind", &C::actor_kind,
                         {{"gaussian", ActorKind::kGaussian}, {"deterministic", ActorKind::kDeterministic}},
                         "preset: tanh-squashed Gaussian, or tanh(network) with exploration noise"),
          bool_setting("actor_target", &C::actor_target, "preset: keep a Polyak copy of the actor for the target"),
          number_setting("target_noise", &C::target_noise, nonneg,
                         "preset: std of the target policy smoothing noise (0: none)"),
          number_setting("target_noise_clip", &C::target_noise_clip, nonneg, "preset: that noise clipped to +-c"),
          integer_setting("policy_delay", &C::policy_delay, 1, LLONG_MAX,
                          "preset: critic steps per actor, temperature and target step"),
          bool_setting("entropy", &C::entropy,
                       "preset: the entropy term and a learned temperature (needs the gaussian actor)"),
          choice_setting("policy_critics", &C::policy_critics,
                         {{"first", PolicyCritics::kFirst}, {"min", PolicyCritics::kMin}, {"mean", PolicyCritics::kMean}},
                         "preset: the actor's loss on Q_1, on the minimum over the critics, or on their mean (TD7)"),
          number_setting("exploration_noise", &C::exploration_noise, nonneg,
                         "std of the noise added to a deterministic actor's action when collecting data"),
          number_setting("gamma", &C::gamma, NumberRange::closed(0, 1), "discount"),
          number_setting("tau", &C::tau, NumberRange::open_closed(0, 1), "Polyak rate of the target networks"),
          number_setting("critic_lr", &C::critic_lr, positive, "Adam learning rate of the critics"),
          number_setting("actor_lr", &C::actor_lr, positive, "Adam learning rate of the actor"),
          number_setting("alpha_lr", &C::alpha_lr, positive, "Adam learning rate of the log-temperature"),
          number_setting("adam_beta1", &C::adam_beta1, NumberRange::half_open(0, 1), "Adam's beta1"),
          number_setting("adam_beta2", &C::adam_beta2, NumberRange::half_open(0, 1), "Adam's beta2"),
          number_setting("adam_epsilon", &C::adam_epsilon, positive, "Adam's epsilon"),
          integer_setting("batch_size", &C::batch_size, 1, LLONG_MAX, "transitions of one gradient step"),
          number_setting("initial_log_alpha", &C::initial_log_alpha, any, "log-temperature at the start"),
          number_setting("target_entropy", &C::target_entropy, any,
                         "the temperature's entropy target (the presets set -act_dim)"),
          number_setting("log_std_min", &C::log_std_min, any,
                         "the gaussian actor's log-std is squashed into [log_std_min, log_std_max]"),
          number_setting("log_std_max", &C::log_std_max, any, "see log_std_min"),
          choice_setting("representation", &C::representation,
                         {{"none", Representation::kNone}, {"sale", Representation::kSale}},
                         "what the critics and the actor read beside (s, a): none, or TD7's SALE embeddings (encoders "
                         "trained to predict the next state's embedding; the critics and the actor become SALE's "
                         "networks, sale_hidden wide, and hidden is not read)"),
          integer_setting("sale_zs_dim", &C::sale_zs_dim, 1, 65536, "SALE: the size of the embeddings zs and zsa"),
          integer_setting("sale_hidden", &C::sale_hidden, 1, 65536,
                          "SALE: the hidden width of the encoders, the critics and the actor"),
          number_setting("encoder_lr", &C::encoder_lr, positive, "SALE: Adam learning rate of the encoders"),
          choice_setting("replay", &C::replay, {{"uniform", ReplayKind::kUniform}, {"lap", ReplayKind::kLap}},
                         "sampling of the replay buffer: uniform, or LAP's priorities max(|TD|, lap_min_priority)^"
                         "lap_alpha with the Huber loss that matches them (TD7)"),
          number_setting("lap_alpha", &C::lap_alpha, NumberRange::open_closed(0, 1), "LAP's exponent of the priority"),
          number_setting("lap_min_priority", &C::lap_min_priority, positive,
                         "LAP's floor of |TD error| in a priority, and the Huber loss's threshold"),
          bool_setting("target_clip", &C::target_clip,
                       "clip the target's bootstrapped value to the range of the targets seen until the last refresh "
                       "(TD7; [0, 0] before the first)"),
          choice_setting("target_update", &C::target_update,
                         {{"polyak", TargetUpdate::kPolyak}, {"hard", TargetUpdate::kHard}},
                         "the target networks: Polyak averaging (tau) at every policy step, or a copy every "
                         "target_refresh_interval updates (TD7)"),
          integer_setting("target_refresh_interval", &C::target_refresh_interval, 1, LLONG_MAX,
                          "updates between hard target copies, LAP's reset of its highest priority and the target "
                          "clip's new range"),
          bool_setting("policy_checkpoints", &C::policy_checkpoints,
                       "TD7's policy checkpoints: the updates in batches at the ends of episodes (one per step "
                       "taken), and evaluations and best.bin of the policy kept by the checkpoint rule (the one of "
                       "the best lowest return over its judged episodes)"),
          integer_setting("policy_checkpoint_episodes", &C::policy_checkpoint_episodes, 1, 1000000,
                          "policy checkpoints: the training episodes a policy is judged on once late (one before)"),
          integer_setting("policy_checkpoint_late_updates", &C::policy_checkpoint_late_updates, 0, LLONG_MAX,
                          "policy checkpoints: the update from which they are late"),
          number_setting("policy_checkpoint_decay", &C::policy_checkpoint_decay, NumberRange::open_closed(0, 1),
                         "policy checkpoints: the factor on the kept policy's score when late begins"),
          precision_setting(),
          bool_setting("bf16_fp32_actor_gradient", &C::bf16_fp32_actor_gradient,
                       "under bf16: the critics' backward pass into the actor's loss in fp32"),
          integer_setting("seed", &C::seed, 0, LLONG_MAX, "seed of the networks' initialisation and the noise"),
          integer_setting("threads", &C::threads, 1, 64,
                          "threads of one update (another count sums the gradients in another order)"),
      });
  return table;
}

void LearnerConfig::validate() const {
  require(obs_dim > 0, "obs_dim", "must be positive, got " + std::to_string(obs_dim));
  require(act_dim > 0, "act_dim", "must be positive, got " + std::to_string(act_dim));
  settings().validate(*this);
  // The rules across settings.
  try {
    check_target_rule(target_rule, num_critics);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("learner config: ") + e.what());
  }
  require(!(entropy && actor_kind == ActorKind::kDeterministic), "entropy",
          "needs the gaussian actor (a deterministic actor has no log-probability)");
  require(threads <= batch_size, "threads", "must not exceed batch_size");
  require(log_std_min < log_std_max, "log_std_min", "must be below log_std_max");
}

namespace {

using FieldChanges = std::vector<std::pair<std::string, std::string>>;

// A preset: its name and its settings' changes from the base
// (LearnerConfig's defaults, the SAC paper's learner), in the settings' own
// text, applied in order through the learner's setting table.
struct Preset {
  std::string name;
  FieldChanges changes;
};

FieldChanges joined(FieldChanges a, const FieldChanges& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

// The one table of presets, in the order they are listed.
const std::vector<Preset>& presets() {
  // TD3's target (Fujimoto et al. 2018): a target actor, clipped smoothing
  // noise, the actor and targets every second critic step, the actor's loss
  // on the first critic.
  static const FieldChanges td3_smoothing = {{"actor_target", "true"}, {"target_noise", "0.2"},
                                             {"target_noise_clip", "0.5"}, {"policy_delay", "2"}};
  static const FieldChanges td3_target = joined(td3_smoothing, {{"policy_critics", "first"}});
  // The TD3 paper's network and optimizer: 400-300 networks, Adam at 1e-3
  // for actor and critics, batches of 100. td3's own, and OPAC's by the
  // settings study (results/study.md): against the SAC paper's 256-256,
  // 3e-4 and 256 on Walker2d and Hopper, five seeds each, the 95% intervals
  // of the IQM overlap, and by the rule fixed before the runs the cheaper
  // setting wins; this one costs 30% fewer multiply-adds an update.
  static const FieldChanges td3_paper_network = {
      {"hidden", "400,300"}, {"actor_lr", "1e-3"}, {"critic_lr", "1e-3"}, {"batch_size", "100"}};
  // OPAC (the paper's Algorithm 1): three critics, TD3's target, the
  // Gaussian actor with its entropy term, and a rule over the critics.
  const auto opac = [&](const std::string& rule) {
    return joined(joined({{"num_critics", "3"}, {"target_rule", rule}}, td3_target), td3_paper_network);
  };
  // TD7's parts (Fujimoto et al. 2023): SALE, LAP, the target clip and hard
  // target copies every 250 updates, at the TD7 paper's sizes (the base's
  // 256-wide networks, Adam at 3e-4, batches of 256).
  static const FieldChanges td7_parts = {{"representation", "sale"},
                                         {"replay", "lap"},
                                         {"target_clip", "true"},
                                         {"target_update", "hard"}};
  static const std::vector<Preset> table = {
      {"opac_mean", opac("mean_of_smaller_two")},
      {"opac_median", opac("median")},
      {"sac", {}},
      {"td3", joined(joined({{"actor_kind", "deterministic"}, {"entropy", "false"}}, td3_target), td3_paper_network)},
      // TD7: TD3's target with its actor loss on the mean of the two critics.
      {"td7", joined(joined(joined({{"actor_kind", "deterministic"}, {"entropy", "false"}}, td3_smoothing),
                            {{"policy_critics", "mean"}}),
                     td7_parts)},
      // OPAC's target (three critics, the mean of the smaller two, the
      // Gaussian actor with its entropy) with TD7's parts at TD7's sizes.
      {"opac_sale",
       joined(joined({{"num_critics", "3"}, {"target_rule", "mean_of_smaller_two"}}, td3_target), td7_parts)},
  };
  return table;
}

}  // namespace

std::vector<std::string> LearnerConfig::preset_names() {
  std::vector<std::string> names;
  for (const Preset& p : presets()) names.push_back(p.name);
  return names;
}

std::vector<std::pair<std::string, std::string>> LearnerConfig::preset_changes(const std::string& name) {
  for (const Preset& p : presets()) {
    if (p.name == name) return p.changes;
  }
  std::string known;
  for (const auto& n : preset_names()) known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument("learner config: preset '" + printable(name) + "' is unknown (" + known + ")");
}

LearnerConfig LearnerConfig::preset_config(const std::string& name, int obs_dim, int act_dim) {
  LearnerConfig c;
  for (const auto& [key, value] : preset_changes(name)) c.set(key, value);
  c.preset = name;
  c.obs_dim = obs_dim;
  c.act_dim = act_dim;
  c.target_entropy = -static_cast<double>(act_dim);  // every preset's: -act_dim (the SAC paper's)
  return c;
}

std::string LearnerConfig::to_yaml() const {
  std::ostringstream o;
  o << "preset: " << preset << "\n";
  o << "obs_dim: " << obs_dim << "\n";
  o << "act_dim: " << act_dim << "\n";
  return o.str() + settings().to_yaml(*this);
}

std::string LearnerConfig::json_members() const {
  return "\"preset\": " + json_quote(preset) + ", \"obs_dim\": " + std::to_string(obs_dim) +
         ", \"act_dim\": " + std::to_string(act_dim) + ", " + settings().json_members(*this);
}

std::vector<std::string> LearnerConfig::field_names() { return settings().names(); }

void LearnerConfig::set(const std::string& key, const std::string& value) { settings().set(*this, key, value); }

}  // namespace opac
