// Value-bias diagnostics: what the critics estimate against what the policy
// actually earns (the TD3 paper's Figure 1 method, for every preset).
//
// At an evaluation, a few episodes of the policy the critics evaluate are
// rolled out: the stochastic policy pi for the entropy presets, mu for TD3.
// Along them, at every state whose discounted tail is known, the critics'
// estimate at (s_t, a_t), combined by the preset's target rule, is compared
// with the discounted return collected from there. For the entropy presets
// that return is the soft return the critics learn (the target
// y = r + gamma (1 - d) (Q'(s', a') - alpha log pi(a'|s')) unrolled):
//
//   G_t = r_t + sum_{k >= 1} gamma^k (r_{t+k} - alpha log pi(a_{t+k}|s_{t+k}))
//
// summed to the episode's end. The tail is known for every state of an
// episode that terminated, and for the states at least `horizon` steps
// before a truncation (the part cut off then weighs at most gamma^horizon).
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <vector>

#include "opac/nn/mlp.hpp"
#include "opac/learner/actors.hpp"
#include "opac/learner/critic_ensemble.hpp"
#include "opac/learner/learner.hpp"
#include "opac/sim/environment.hpp"

namespace opac {

class Random;

// One rolled-out episode: obs[t] and actions[t] are s_t and a_t, rewards[t]
// is r_t, log_probs[t] is log pi(a_t|s_t) (0 for a deterministic policy).
struct ValueEpisode {
  std::vector<std::vector<double>> obs;
  std::vector<std::vector<double>> actions;
  std::vector<double> rewards;
  std::vector<double> log_probs;
  bool terminated = false;  // ended in a true terminal state (else truncated)
  size_t length() const { return rewards.size(); }
};

// One row of values.csv. Means are over the sampled states; NaN when no
// state qualified (and `entropy` is NaN for a deterministic policy).
struct ValueRow {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  int64_t step = 0;
  double estimate = kNaN;    // mean of the target rule applied to Q_i(s, a)
  double ret = kNaN;         // mean discounted (soft) return from s
  double bias = kNaN;        // estimate - ret
  double critic_std = kNaN;  // mean population std of Q_i(s, a) over i
  double alpha = 0;          // temperature (0 without the entropy term)
  double entropy = kNaN;     // mean -log pi(a|s) over every rolled-out step
  int64_t states = 0;        // sampled states
};

// G_t of every step t of the episode (see the top of this file).
std::vector<double> soft_returns(const ValueEpisode& episode, double gamma, double alpha);

// The steps whose discounted tail is known: all of a terminated episode, and
// t <= length - horizon of a truncated one.
std::vector<size_t> known_tail_steps(const ValueEpisode& episode, int horizon);

// q (critics x states) = Q_i(obs_b, act_b) for observation and action batches
// (features x states).
using CriticValues = std::function<void(const MatrixT<float>& obs, const MatrixT<float>& act, MatrixT<float>& q)>;

// The row for `episodes` given the critics: samples every known-tail state,
// evaluates the critics there and compares with the soft returns. The
// entropy is reported for a stochastic policy only.
ValueRow value_row(int64_t step, const std::vector<ValueEpisode>& episodes, const CriticValues& critics,
                   TargetRule rule, double gamma, double alpha, int horizon, bool stochastic);

// A copy of a learner's actor and critics (under SALE with its fixed
// encoder, whose embeddings both read), taken between updates, that rolls
// out the policy the critics evaluate without touching the learner (its own
// generator draws the policy's noise) and evaluates the critics.
class ValueProbe {
 public:
  explicit ValueProbe(const Learner& learner);

  // A sample of pi with its log-probability, or mu with log-probability 0.
  void act(const std::vector<double>& obs, Random& rng, std::vector<double>& action, double& log_prob);
  void critic_values(const MatrixT<float>& obs, const MatrixT<float>& act, MatrixT<float>& q);

  // One episode of act() on `env`, from reset(seed) to its end.
  ValueEpisode rollout(Environment& env, uint64_t seed, Random& rng);

  // value_row over one rollout per seed.
  ValueRow measure(int64_t step, Environment& env, const std::vector<uint64_t>& seeds, Random& rng, int horizon);

 private:
  int obs_dim_, act_dim_;
  TargetRule rule_;
  double gamma_;
  double alpha_;
  float log_std_min_, log_std_max_;
  std::optional<GaussianActor<float>> gaussian_;
  std::optional<DeterministicActor<float>> deterministic_;
  std::optional<CriticEnsemble<float>> critics_;
  CriticWorkspace<float> workspace_;
  // Under SALE the learner's SALE networks instead (sale_gaussian_: its
  // actor's kind), with the work space of their passes.
  std::optional<SaleModel<float>> sale_;
  bool sale_gaussian_ = false;
  SaleWork<float> sale_work_;
  MatrixT<float> obs_;
  GaussianSample<float> sample_;
  MlpTape<float> tape_;
  MatrixT<float> out_;
};

}  // namespace opac
