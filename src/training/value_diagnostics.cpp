#include "opac/training/value_diagnostics.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "opac/util/random.hpp"

namespace opac {

std::vector<double> soft_returns(const ValueEpisode& episode, double gamma, double alpha) {
  const size_t n = episode.length();
  if (episode.log_probs.size() != n) throw std::invalid_argument("soft_returns: one log-probability per step needed");
  std::vector<double> g(n);
  // G_t = r_t + gamma (G_{t+1} - alpha log pi_{t+1}), backwards from the end.
  double next = 0;  // G_{t+1} - alpha log pi_{t+1}; 0 past the last step
  for (size_t k = n; k-- > 0;) {
    g[k] = episode.rewards[k] + gamma * next;
    next = g[k] - alpha * episode.log_probs[k];
  }
  return g;
}

std::vector<size_t> known_tail_steps(const ValueEpisode& episode, int horizon) {
  if (horizon < 0) throw std::invalid_argument("known_tail_steps: horizon must be >= 0");
  const size_t n = episode.length();
  std::vector<size_t> steps;
  const size_t last = episode.terminated ? n : (n >= static_cast<size_t>(horizon) ? n - horizon + 1 : 0);
  for (size_t t = 0; t < last && t < n; ++t) steps.push_back(t);
  return steps;
}

ValueRow value_row(int64_t step, const std::vector<ValueEpisode>& episodes, const CriticValues& critics,
                   TargetRule rule, double gamma, double alpha, int horizon, bool stochastic) {
  ValueRow row;
  row.step = step;
  row.alpha = alpha;

  // Entropy over every step rolled out (NaN for a deterministic policy).
  double log_prob_sum = 0;
  size_t all_steps = 0;
  for (const ValueEpisode& e : episodes) {
    for (double lp : e.log_probs) log_prob_sum += lp;
    all_steps += e.length();
  }
  if (stochastic && all_steps > 0) row.entropy = -log_prob_sum / static_cast<double>(all_steps);

  // The sampled states, their actions and soft returns.
  std::vector<const ValueEpisode*> from;
  std::vector<size_t> at;
  std::vector<double> returns;
  for (const ValueEpisode& e : episodes) {
    const std::vector<double> g = soft_returns(e, gamma, alpha);
    for (size_t t : known_tail_steps(e, horizon)) {
      from.push_back(&e);
      at.push_back(t);
      returns.push_back(g[t]);
    }
  }
  const Eigen::Index m = static_cast<Eigen::Index>(returns.size());
  row.states = m;
  if (m == 0) return row;

  const Eigen::Index obs_dim = static_cast<Eigen::Index>(from[0]->obs[at[0]].size());
  const Eigen::Index act_dim = static_cast<Eigen::Index>(from[0]->actions[at[0]].size());
  MatrixT<float> obs(obs_dim, m), act(act_dim, m);
  for (Eigen::Index b = 0; b < m; ++b) {
    const std::vector<double>& o = from[b]->obs[at[b]];
    const std::vector<double>& a = from[b]->actions[at[b]];
    if (static_cast<Eigen::Index>(o.size()) != obs_dim || static_cast<Eigen::Index>(a.size()) != act_dim) {
      throw std::invalid_argument("value_row: states or actions of different sizes");
    }
    for (Eigen::Index i = 0; i < obs_dim; ++i) obs(i, b) = static_cast<float>(o[i]);
    for (Eigen::Index i = 0; i < act_dim; ++i) act(i, b) = static_cast<float>(a[i]);
  }
  MatrixT<float> q;
  critics(obs, act, q);
  if (q.cols() != m || q.rows() < 1) throw std::logic_error("value_row: the critics gave a batch of another size");
  RowVectorT<float> combined;
  combine_target_values(rule, q, combined);

  double estimate = 0, ret = 0, spread = 0;
  for (Eigen::Index b = 0; b < m; ++b) {
    estimate += combined(b);
    ret += returns[b];
    const double mean = q.col(b).cast<double>().mean();
    spread += std::sqrt((q.col(b).cast<double>().array() - mean).square().mean());
  }
  row.estimate = estimate / static_cast<double>(m);
  row.ret = ret / static_cast<double>(m);
  row.bias = row.estimate - row.ret;
  row.critic_std = spread / static_cast<double>(m);
  return row;
}

// ---- ValueProbe ------------------------------------------------------------
ValueProbe::ValueProbe(const Learner& learner)
    : obs_dim_(learner.config().obs_dim),
      act_dim_(learner.config().act_dim),
      rule_(learner.config().target_rule),
      gamma_(learner.config().gamma),
      alpha_(learner.config().entropy ? static_cast<double>(learner.alpha()) : 0.0),
      log_std_min_(static_cast<float>(learner.config().log_std_min)),
      log_std_max_(static_cast<float>(learner.config().log_std_max)) {
  const LearnerConfig& c = learner.config();
  if (const SaleModel<float>* sale = learner.sale_model()) {
    sale_.emplace(*sale);
    sale_gaussian_ = c.actor_kind == ActorKind::kGaussian;
    sale_work_ = sale_->make_work();
    return;
  }
  critics_.emplace(learner.critics());
  if (c.actor_kind == ActorKind::kGaussian) {
    gaussian_.emplace(c.obs_dim, c.act_dim, c.hidden, log_std_min_, log_std_max_);
    gaussian_->network().set_parameters(learner.actor_network().parameters());
  } else {
    deterministic_.emplace(c.obs_dim, c.act_dim, c.hidden);
    deterministic_->network().set_parameters(learner.actor_network().parameters());
  }
  workspace_ = critics_->make_workspace();
}

void ValueProbe::act(const std::vector<double>& obs, Random& rng, std::vector<double>& action, double& log_prob) {
  if (obs.size() != static_cast<size_t>(obs_dim_)) {
    throw std::invalid_argument("ValueProbe::act: observation has " + std::to_string(obs.size()) +
                                " values, expected " + std::to_string(obs_dim_));
  }
  action.resize(act_dim_);
  const bool gaussian = gaussian_.has_value() || (sale_ && sale_gaussian_);
  if (gaussian) {
    ensure_shape(sample_.noise, act_dim_, 1);
    for (int k = 0; k < act_dim_; ++k) sample_.noise(k, 0) = static_cast<float>(rng.normal());
  }
  if (sale_) {
    ensure_shape(obs_, obs_dim_, 1);
    for (int i = 0; i < obs_dim_; ++i) obs_(i, 0) = static_cast<float>(obs[i]);
    const MatrixT<float>& out = sale_->actor_output(sale_work_, obs_);
    sale_work_.zs_current = false;  // the next call's s is another
    if (gaussian) {
      squashed_gaussian_sample(out, act_dim_, log_std_min_, log_std_max_, sample_);
    } else {
      out_ = out.array().tanh().matrix();
    }
  } else if (gaussian) {
    ensure_shape(sample_.tape.input(), obs_dim_, 1);
    for (int i = 0; i < obs_dim_; ++i) sample_.tape.input()(i, 0) = static_cast<float>(obs[i]);
    gaussian_->sample(sample_);
  } else {
    ensure_shape(tape_.input(), obs_dim_, 1);
    for (int i = 0; i < obs_dim_; ++i) tape_.input()(i, 0) = static_cast<float>(obs[i]);
    deterministic_->forward(tape_, out_);
  }
  for (int k = 0; k < act_dim_; ++k) action[k] = gaussian ? sample_.action(k, 0) : out_(k, 0);
  log_prob = gaussian ? sample_.log_prob(0) : 0;
}

void ValueProbe::critic_values(const MatrixT<float>& obs, const MatrixT<float>& act, MatrixT<float>& q) {
  if (sale_) {
    sale_->fixed_zs(sale_work_, obs);
    sale_->evaluate_for_policy(sale_work_, sale_->num_critics(), obs, act, q);
    sale_work_.zs_current = false;
    return;
  }
  critics_->evaluate_for_policy(workspace_, critics_->size(), obs, act, q);
}

ValueEpisode ValueProbe::rollout(Environment& env, uint64_t seed, Random& rng) {
  ValueEpisode e;
  std::vector<double> obs = env.reset(seed);
  std::vector<double> action;
  for (;;) {
    double log_prob = 0;
    act(obs, rng, action, log_prob);
    const StepResult r = env.step(action);
    e.obs.push_back(obs);
    e.actions.push_back(action);
    e.rewards.push_back(r.reward);
    e.log_probs.push_back(log_prob);
    if (r.done()) {
      e.terminated = r.terminal;
      return e;
    }
    obs = env.observation();
  }
}

ValueRow ValueProbe::measure(int64_t step, Environment& env, const std::vector<uint64_t>& seeds, Random& rng,
                             int horizon) {
  std::vector<ValueEpisode> episodes;
  for (uint64_t seed : seeds) episodes.push_back(rollout(env, seed, rng));
  return value_row(
      step, episodes,
      [this](const MatrixT<float>& obs, const MatrixT<float>& act, MatrixT<float>& q) { critic_values(obs, act, q); },
      rule_, gamma_, alpha_, horizon, gaussian_.has_value() || (sale_ && sale_gaussian_));
}

}  // namespace opac
