// Every hyperparameter of the learner, and its presets. The defaults below
// are the base every preset starts from: the SAC paper's learner (Haarnoja
// et al. 2018: two critics and their minimum, the Gaussian actor with a
// learned temperature, 256-256 networks, Adam at 3e-4, batches of 256).
// Each preset is a list of changes to it (learner_config.cpp's one table:
// sac changes nothing; td3 and the OPAC presets take TD3's target and the
// TD3 paper's network and optimizer; td7 and opac_sale add TD7's parts at the
// TD7 paper's sizes), and sets target_entropy to -act_dim.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "opac/nn/precision.hpp"
#include "opac/learner/critic_ensemble.hpp"
#include "opac/util/settings.hpp"

namespace opac {

enum class ActorKind {
  kGaussian,       // tanh-squashed Gaussian (OPAC, SAC)
  kDeterministic,  // tanh(network) with Gaussian exploration noise (TD3)
};

enum class PolicyCritics {
  kFirst,  // actor loss uses Q_1 only (OPAC's Equation 6, TD3)
  kMin,    // actor loss uses min_i Q_i (SAC)
  kMean,   // actor loss uses the mean over the critics (TD7)
};

// What the critics and the actor read beside (s, a): nothing more, or
// TD7's SALE embeddings zs = f(s), zsa = g(zs, a) (sale.hpp, sale_model.hpp).
enum class Representation { kNone, kSale };


// How the replay buffer is sampled: uniformly, or by LAP's priorities
// (Fujimoto et al. 2020, as TD7 runs it: priority max(|TD error|,
// lap_min_priority)^lap_alpha, and the critics' loss the Huber loss that
// matches it).
enum class ReplayKind { kUniform, kLap };

// How the target networks follow: Polyak averaging at every policy step,
// or a hard copy every target_refresh_interval updates (TD7).
enum class TargetUpdate { kPolyak, kHard };

struct LearnerConfig {
  std::string preset = "sac";  // name of the preset this came from (the base is sac's)
  int obs_dim = 0;             // task
  int act_dim = 0;             // task
  std::vector<int> hidden = {256, 256};

  int num_critics = 2;                               // preset
  TargetRule target_rule = TargetRule::kMin;         // preset
  ActorKind actor_kind = ActorKind::kGaussian;       // preset
  bool actor_target = false;                         // preset: keep and use pi'
  double target_noise = 0.0;                         // preset: sigma of target smoothing (0 = none)
  double target_noise_clip = 0.0;                    // preset: c
  int policy_delay = 1;                              // preset
  bool entropy = true;                               // preset: entropy term and learned temperature
  PolicyCritics policy_critics = PolicyCritics::kMin;  // preset
  double exploration_noise = 0.1;                      // deterministic actor only: sigma added to mu

  double gamma = 0.99;
  double tau = 0.005;
  double critic_lr = 3e-4;
  double actor_lr = 3e-4;
  double alpha_lr = 3e-4;
  double adam_beta1 = 0.9;
  double adam_beta2 = 0.999;
  double adam_epsilon = 1e-8;
  int batch_size = 256;
  double initial_log_alpha = 0.0;
  double target_entropy = 0.0;  // -act_dim, set by the presets
  double log_std_min = -5.0;    // log-std squashed into [min, max] by tanh
  double log_std_max = 2.0;

  // TD7's parts, each an option of the one rule (docs/algorithm.md):
  // SALE: the encoders, trained first in every update; the critics and the
  // actor become SALE's networks (sale_hidden wide; `hidden` is not read),
  // and read the fixed encoder's embeddings; the encoders' copies are
  // refreshed every target_refresh_interval updates.
  Representation representation = Representation::kNone;
  int sale_zs_dim = 256;     // zs and zsa
  int sale_hidden = 256;     // every SALE network's hidden width
  double encoder_lr = 3e-4;  // Adam learning rate of the encoders
  ReplayKind replay = ReplayKind::kUniform;
  double lap_alpha = 0.4;         // LAP's exponent
  double lap_min_priority = 1.0;  // LAP's floor of |TD error|, and the Huber loss's threshold
  // The bootstrapped value of the target clipped to the range of every
  // target seen until the last refresh ([0, 0] before the first).
  bool target_clip = false;
  TargetUpdate target_update = TargetUpdate::kPolyak;
  // Updates between the hard target copies, LAP's reset of the highest
  // priority and the target clip's new range.
  int target_refresh_interval = 250;
  // TD7's policy checkpoints, which the trainer runs (training/
  // policy_checkpoints.hpp): updates in batches at the ends of episodes, and
  // the policy evaluated and deployed the one the checkpoint rule keeps.
  bool policy_checkpoints = false;
  int policy_checkpoint_episodes = 20;              // episodes a policy is judged on, late
  int64_t policy_checkpoint_late_updates = 750000;  // from this update on: late
  double policy_checkpoint_decay = 0.9;             // the kept policy's score, once, when late begins

  // Products of every forward and backward pass: fp32, or bf16 inputs with
  // float accumulation (weights, gradients, Adam, biases, losses and the
  // replay buffer stay float). bf16 needs a CPU with AVX512-BF16; the
  // learner refuses it at construction otherwise.
  Precision precision = Precision::kFp32;
  // Under bf16, the products kept in fp32 (to find which rounding costs
  // return, and to keep a small product exact): every network's first layer
  // (the observations and actions as they are), the critics' output layer,
  // and the critics' input-gradient pass into the actor's loss. The
  // `precision` setting names precision and the first two at once (fp32,
  // bf16, bf16_fp32_edges, bf16_fp32_first_layer, bf16_fp32_critic_output:
  // precision_name), so that config.yaml and a checkpoint hold the whole
  // variant in one word; the third is a setting of its own.
  bool bf16_fp32_first_layer = false;
  bool bf16_fp32_critic_output = false;
  bool bf16_fp32_actor_gradient = false;

  uint64_t seed = 0;
  int threads = 1;  // threads of one update: the same update rule, but the
                    // gradients are summed in another order, so a run with
                    // another thread count follows another trajectory

  // Throws std::invalid_argument naming the first bad field.
  void validate() const;

  // The base with a preset's changes (preset_names(): opac_mean,
  // opac_median, sac, td3, td7, opac_sale); throws std::invalid_argument on another name.
  static LearnerConfig preset_config(const std::string& name, int obs_dim, int act_dim);
  static std::vector<std::string> preset_names();
  // A preset's changes to the base, (field, text) in the order applied.
  static std::vector<std::pair<std::string, std::string>> preset_changes(const std::string& name);

  // "key: value" lines of every field, for run logs and config.yaml.
  std::string to_yaml() const;
  // The same fields as the members of a JSON object, typed.
  std::string json_members() const;

  // Sets the field named `key` from its text form (as to_yaml writes it;
  // hidden as "256,256" or "[256, 256]"). Throws std::invalid_argument for an
  // unknown key or a value that does not parse, naming both.
  void set(const std::string& key, const std::string& value);
  static std::vector<std::string> field_names();

  // The one description of every settable field (name, member, parser,
  // range, help): set, validate, to_yaml, field_names and the docs' table
  // all read it.
  static const SettingTable<LearnerConfig>& settings();
};

// The name of a configuration's precision variant (the `precision`
// setting's text): fp32, bf16, bf16_fp32_edges, bf16_fp32_first_layer or
// bf16_fp32_critic_output.
std::string precision_name(const LearnerConfig& config);

}  // namespace opac
