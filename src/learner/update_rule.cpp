// The update rule: one gradient step of the learner, Algorithm 1 of the OPAC
// paper with its lines numbered as in docs/algorithm.md. SAC and TD3 are the
// same rule with other presets (LearnerConfig); N critics Q_k with targets
// Q'_k, the actor pi with its target pi' (OPAC, TD3), temperature alpha:
//
//   1. a batch (s, a, r, s', d) from the replay buffer (the trainer samples
//      it and passes it to update());
//   2. the target action: u ~ pi'(.|s') reparameterised, logp' = log pi'(u|s'),
//      a' = clip(tanh(u) + clip(sigma eps, -c, c), -1, 1), eps ~ N(0, 1)
//      (SAC: a sample of pi itself, no smoothing; TD3: mu'(s'), no logp');
//   3. the target critics' values q_k = Q'_k(s', a') combined by the target
//      rule (min; mean of the smaller two; median);
//   4. y = r + gamma (1 - d) (combine_k q_k - alpha logp');
//   5. the critic loss sum_k mean_b (Q_k(s_b, a_b) - y_b)^2, one Adam step
//      of every critic;
//   6. every policy_delay-th step:
//      the actor loss mean_b (alpha log pi(a~_b|s_b) - Q(s_b, a~_b)),
//        a~ ~ pi(.|s) reparameterised (TD3: mu(s), and alpha = 0 without
//        the entropy term), Q = Q_1 (OPAC, TD3) or min_k Q_k (SAC),
//        one Adam step of the actor;
//      the temperature loss -log_alpha mean_b (log pi(a~_b|s_b) + target_entropy),
//        one Adam step of log_alpha (OPAC, SAC);
//      the Polyak averaging theta' <- tau theta + (1 - tau) theta' of every
//        target network.
//
// Under representation sale (TD7's SALE, sale_model.hpp) each update begins
// with the encoder's step:
//   0. the encoder loss mean_b (g(f(s_b), a_b) - f(s'_b))^2 / zs_dim, with
//      f(s') held fixed, and one Adam step of f and g;
// and lines 2-6 run the same with SALE's networks: the critics read the
// fixed encoder's (zsa, zs) of (s, a), the target the fixed target
// encoder's of (s', a'), the actor zs of the fixed encoder, and dQ/da
// follows a into the critic's head and into zsa = g~(zs, a). Every
// target_refresh_interval updates the encoders' copies are refreshed.
//
// Each pass runs on every slice of the batch at once, one per thread
// (learner.cpp cuts the batch into them); the gradient steps sum the
// slices' gradients (gradient_steps.hpp: fp32 or bf16). The networks'
// passes are the networks' own: the squashed Gaussian's sample, log pi and
// backward pass in actors.cpp, the critics' forward and backward passes and
// the target rules in critic_ensemble.cpp.
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "opac/learner/gradient_steps.hpp"
#include "opac/learner/learner.hpp"
#include "opac/util/finite.hpp"

namespace opac {
namespace {

// The critics and the actor as the gradient steps see them: each network,
// the slices' gradients of it, its optimiser and its name.
template <typename T>
class CriticNetworks final : public SteppedNetworks<T> {
 public:
  CriticNetworks(CriticEnsemble<T>& critics, std::vector<Adam<T>>& optimizers,
                 const std::vector<LearnerSlice<T>>& slices)
      : critics_(critics), optimizers_(optimizers), slices_(slices) {}
  int count() const override { return critics_.size(); }
  Mlp<T>& network(int i) const override { return critics_.critic(i); }
  const VectorT<T>& slice_gradient(int k, int i) const override { return slices_[k].critics.gradients[i]; }
  Adam<T>& optimizer(int i) const override { return optimizers_[i]; }
  std::string name(int i) const override { return "critic " + std::to_string(i + 1); }

 private:
  CriticEnsemble<T>& critics_;
  std::vector<Adam<T>>& optimizers_;
  const std::vector<LearnerSlice<T>>& slices_;
};

template <typename T>
class ActorNetwork final : public SteppedNetworks<T> {
 public:
  ActorNetwork(Mlp<T>& actor, Adam<T>& optimizer, const std::vector<LearnerSlice<T>>& slices)
      : actor_(actor), optimizer_(optimizer), slices_(slices) {}
  int count() const override { return 1; }
  Mlp<T>& network(int) const override { return actor_; }
  const VectorT<T>& slice_gradient(int k, int) const override { return slices_[k].actor_gradients; }
  Adam<T>& optimizer(int) const override { return optimizer_; }
  std::string name(int) const override { return "actor"; }

 private:
  Mlp<T>& actor_;
  Adam<T>& optimizer_;
  const std::vector<LearnerSlice<T>>& slices_;
};

// The parts of one group of SALE's networks (the encoder, the critics or
// the actor) as the gradient steps see them: network k's part p at index
// k * parts + p, with its Adam at the same index of `optimizers` (the
// learner's order) and its slices' gradients in their SaleWork.
enum class SaleGroup { kEncoder, kCritics, kActor };

template <typename T>
class SalePartSteps final : public SteppedNetworks<T> {
 public:
  SalePartSteps(SaleModel<T>& model, SaleGroup group, std::vector<Adam<T>>& optimizers,
                const std::vector<LearnerSlice<T>>& slices)
      : model_(model), group_(group), optimizers_(optimizers), slices_(slices), parts_(net(0).num_parts()) {}
  int count() const override { return (group_ == SaleGroup::kCritics ? model_.num_critics() : 1) * parts_; }
  Mlp<T>& network(int i) const override { return net(i / parts_).part(i % parts_); }
  const VectorT<T>& slice_gradient(int k, int i) const override {
    const SaleWork<T>& w = slices_[k].sale;
    const SaleGradients<T>& g = group_ == SaleGroup::kEncoder   ? w.encoder.gradients
                                : group_ == SaleGroup::kCritics ? w.critic_gradients[i / parts_]
                                                                : w.actor_gradients;
    return g[i % parts_];
  }
  Adam<T>& optimizer(int i) const override { return optimizers_[i]; }
  std::string name(int i) const override {
    const std::string network = group_ == SaleGroup::kEncoder   ? std::string("encoder")
                                : group_ == SaleGroup::kCritics ? "critic " + std::to_string(i / parts_ + 1)
                                                                : std::string("actor");
    return network + " " + net(i / parts_).part_name(i % parts_);
  }

 private:
  SaleParts<T>& net(int k) const {
    if (group_ == SaleGroup::kEncoder) return model_.encoder();
    if (group_ == SaleGroup::kCritics) return model_.critic(k);
    return model_.actor();
  }
  SaleModel<T>& model_;
  SaleGroup group_;
  std::vector<Adam<T>>& optimizers_;
  const std::vector<LearnerSlice<T>>& slices_;
  int parts_;
};

}  // namespace

template <typename T>
UpdateStats<T> BasicLearner<T>::update(const Batch<T>& batch) {
  // Line 1: the batch, sampled by the caller.
  const Eigen::Index n = batch.size();
  if (n != config_.batch_size) {
    throw std::invalid_argument("Learner::update: batch has " + std::to_string(n) + " transitions, batch_size is " +
                                std::to_string(config_.batch_size));
  }
  const bool policy_step = updates_ % config_.policy_delay == 0;
  UpdateStats<T> stats;
  stats.alpha = alpha();
  // Every random draw of the step, in a fixed order, before the slices run:
  // eps of pi'(.|s') (line 2), the smoothing noise (line 2), eps of pi(.|s)
  // (line 6).
  if (gaussian()) fill_normal(policy_noise_, config_.act_dim, n);
  if (config_.target_noise > 0) fill_normal(smoothing_noise_, config_.act_dim, n);
  if (policy_step && gaussian()) fill_normal(actor_noise_, config_.act_dim, n);
  scatter(batch);
  const T scale = T(1) / T(n);

  // Line 0 (SALE) and lines 2-5 on every slice at once: the encoder's loss
  // and its gradients, the target y, the critic loss and its gradients;
  // then, every value checked, one Adam step of the encoder (first, as TD7
  // steps it) and of every critic. The critics' passes read the fixed
  // encoders only, so the encoder's step could not change them.
  auto critic_pass = [this, scale](int i) {
    if (sale_) slice_encoder_loss(slices_[i], scale);
    slice_target(slices_[i]);
    slice_critic_loss(slices_[i], scale);
  };
  team_->run(critic_pass);
  if (sale_) check_encoder_pass();
  check_critic_pass();
  if (sale_) {
    encoder_step();
    for (const auto& s : slices_) stats.encoder_loss += s.sale.encoder_loss;
  }
  critic_step();
  for (const auto& s : slices_) {
    stats.critic_loss += s.critic_loss;
    stats.mean_target += s.y.sum() * scale;
  }
  if (config_.replay == ReplayKind::kLap) {
    ensure_shape(td_errors_, 1, n);
    for (const auto& s : slices_) td_errors_.middleCols(s.begin, s.td_max.cols()) = s.td_max;
  }
  if (config_.target_clip) {
    for (const auto& s : slices_) {
      clip_.seen_lo = std::min(clip_.seen_lo, static_cast<double>(s.y.minCoeff()));
      clip_.seen_hi = std::max(clip_.seen_hi, static_cast<double>(s.y.maxCoeff()));
    }
  }

  // Line 6, every policy_delay-th step: the actor (against the critics just
  // stepped), the temperature, the target networks.
  if (policy_step) {
    auto actor_pass = [this, scale](int i) { slice_actor_loss(slices_[i], scale); };
    team_->run(actor_pass);
    check_actor_pass();
    actor_step();
    if (config_.entropy) temperature_step();
    if (config_.target_update == TargetUpdate::kPolyak) update_target_networks();
    stats.policy_updated = true;
  }
  stats.actor_loss = last_actor_loss_;
  stats.mean_log_prob = last_mean_log_prob_;
  ++updates_;
  if (updates_ % config_.target_refresh_interval == 0) {
    refresh_targets();
    stats.refreshed = true;
  }
  return stats;
}

// Line 0 on one slice: SALE's encoder loss and its gradients.
template <typename T>
void BasicLearner<T>::slice_encoder_loss(LearnerSlice<T>& s, T scale) const {
  sale_->encoder_loss(s.sale, s.batch.obs, s.batch.action, s.batch.next_obs, scale);
}

// Line 0: one Adam step of the encoder's f and g.
template <typename T>
void BasicLearner<T>::encoder_step() {
  gradient_steps_->step(SalePartSteps<T>(*sale_, SaleGroup::kEncoder, sale_encoder_optimizers_, slices_));
}

// An actor's raw output as its kind's action: the squashed Gaussian's
// sample (its noise in `sample`) with log pi, or tanh with no log pi.
template <typename T>
void BasicLearner<T>::action_from_output(const MatrixT<T>& out, GaussianSample<T>& sample, MatrixT<T>& action,
                                         RowVectorT<T>& log_prob) const {
  if (gaussian()) {
    squashed_gaussian_sample(out, config_.act_dim, static_cast<T>(config_.log_std_min),
                             static_cast<T>(config_.log_std_max), sample);
    action = sample.action;
    log_prob = sample.log_prob;
    return;
  }
  action = out.array().tanh().matrix();
  ensure_shape(log_prob, 1, out.cols());
  log_prob.setZero();
}

// Lines 2-4 on one slice: a', logp', the combined target value and y.
template <typename T>
void BasicLearner<T>::slice_target(LearnerSlice<T>& s) const {
  const Eigen::Index n = s.batch.size();
  // Line 2: a' and log pi'(a'|s') from the target policy, or from pi without
  // one (SAC); TD3's deterministic actor has no log-probability. The entropy
  // term is the log-probability of the target policy's own sample u, taken
  // before the smoothing noise is added to tanh(u). Under SALE the actor
  // reads zs' of the fixed target encoder.
  if (sale_) {
    action_from_output(sale_->target_actor_output(s.sale, s.batch.next_obs), s.target_sample, s.target_action,
                       s.target_log_prob);
  } else if (gaussian()) {
    const GaussianActor<T>& policy = config_.actor_target ? *gaussian_target_ : *gaussian_;
    s.target_sample.tape.input() = s.batch.next_obs;
    policy.sample(s.target_sample);
    s.target_action = s.target_sample.action;
    s.target_log_prob = s.target_sample.log_prob;
  } else {
    const DeterministicActor<T>& policy = config_.actor_target ? *deterministic_target_ : *deterministic_;
    s.target_tape.input() = s.batch.next_obs;
    policy.forward(s.target_tape, s.target_action);
    ensure_shape(s.target_log_prob, 1, n);
    s.target_log_prob.setZero();
  }
  // Line 2, target policy smoothing: a' = clip(a' + clip(sigma eps, -c, c), -1, 1).
  if (config_.target_noise > 0) {
    const T sigma = static_cast<T>(config_.target_noise);
    const T c = static_cast<T>(config_.target_noise_clip);
    s.target_action = (s.target_action.array() + (sigma * s.smoothing_noise.array()).cwiseMax(-c).cwiseMin(c))
                          .cwiseMax(T(-1))
                          .cwiseMin(T(1))
                          .matrix();
  }
  // Line 3: q_k = Q'_k(s', a') for every target critic, combined by the
  // preset's target rule into combine_k q_k.
  if (sale_) {
    sale_->evaluate_targets(s.sale, s.batch.next_obs, s.target_action, s.target_q);
  } else {
    critics_.evaluate_targets(s.critics, s.batch.next_obs, s.target_action, s.target_q);
  }
  combine_target_values(config_.target_rule, s.target_q, s.combined);
  // Line 4: y = r + gamma (1 - d) (combine_k q_k - alpha logp'); under
  // target_clip (TD7) the bootstrapped value clipped to [lo, hi] first.
  const T gamma = static_cast<T>(config_.gamma);
  ensure_shape(s.y, 1, n);
  if (config_.target_clip) {
    s.combined = (s.combined.array() - alpha() * s.target_log_prob.array())
                     .cwiseMax(static_cast<T>(clip_.lo))
                     .cwiseMin(static_cast<T>(clip_.hi))
                     .matrix();
    s.y = s.batch.reward.array() + gamma * (T(1) - s.batch.done.array()) * s.combined.array();
    return;
  }
  s.y = s.batch.reward.array() +
        gamma * (T(1) - s.batch.done.array()) * (s.combined.array() - alpha() * s.target_log_prob.array());
}

// Line 5 on one slice: scale * sum_k sum_b (Q_k(s_b, a_b) - y_b)^2 (scale =
// 1 / whole batch, so that the slices add up to sum_k mean_b) and its
// gradient 2 scale (Q_k - y) dQ_k/dtheta_k for every critic, into the
// slice's gradients.
template <typename T>
void BasicLearner<T>::slice_critic_loss(LearnerSlice<T>& s, T scale) const {
  // Under LAP (TD7): the Huber loss at lap_min_priority, and each
  // transition's largest |TD error| for its priority.
  const bool lap = config_.replay == ReplayKind::kLap;
  const CriticLoss how{lap, config_.lap_min_priority};
  RowVectorT<T>* td_max = lap ? &s.td_max : nullptr;
  if (sale_) {
    s.critic_loss = sale_->critic_loss(s.sale, s.batch.obs, s.batch.action, s.y, scale, how, td_max);
    return;
  }
  s.critic_loss = critics_.loss_and_gradients(s.critics, s.batch.obs, s.batch.action, s.y, scale, how, td_max);
}

// Line 5: one Adam step of every critic on the sum of the slices' gradients.
template <typename T>
void BasicLearner<T>::critic_step() {
  if (sale_) {
    gradient_steps_->step(SalePartSteps<T>(*sale_, SaleGroup::kCritics, sale_critic_optimizers_, slices_));
    return;
  }
  gradient_steps_->step(CriticNetworks<T>(critics_, critic_optimizers_, slices_));
}

// Line 6, the actor loss on one slice, and its gradient.
template <typename T>
void BasicLearner<T>::slice_actor_loss(LearnerSlice<T>& s, T scale) const {
  const Eigen::Index n = s.batch.size();
  const MatrixT<T>& obs = s.batch.obs;
  const T alpha_value = alpha();
  // a~ = pi(s) (reparameterised sample, or mu(s)) and the critics' Q of it.
  if (sale_) {
    action_from_output(sale_->actor_output(s.sale, obs), s.policy_sample, s.policy_action, s.log_prob);
  } else if (gaussian()) {
    s.policy_sample.tape.input() = obs;
    gaussian_->sample(s.policy_sample);
    s.policy_action = s.policy_sample.action;
    s.log_prob = s.policy_sample.log_prob;
  } else {
    s.policy_tape.input() = obs;
    deterministic_->forward(s.policy_tape, s.policy_action);
    ensure_shape(s.log_prob, 1, n);
    s.log_prob.setZero();
  }
  const int used = policy_critic_count();
  if (sale_) {
    sale_->evaluate_for_policy(s.sale, used, obs, s.policy_action, s.policy_q);
  } else {
    critics_.evaluate_for_policy(s.critics, used, obs, s.policy_action, s.policy_q);
  }

  // loss = mean_b(alpha log pi(a~_b|s_b) - Q(s_b, a~_b)) with Q = Q_1,
  // min_k Q_k (dL/dQ goes to the critic that gives the minimum) or
  // mean_k Q_k (TD7's; dL/dQ shared equally).
  ensure_shape(s.d_action, config_.act_dim, n);
  ensure_shape(s.d_q, 1, n);
  s.d_action.setZero();
  T q_sum = 0;
  const bool mean = config_.policy_critics == PolicyCritics::kMean;
  for (int i = 0; i < used; ++i) {
    if (mean) {
      s.d_q.setConstant(-scale / static_cast<T>(used));
      q_sum += s.policy_q.row(i).sum() / static_cast<T>(used);
    } else {
      for (Eigen::Index b = 0; b < n; ++b) {
        Eigen::Index argmin;  // the critic with the lowest Q(s_b, a~_b)
        s.policy_q.col(b).minCoeff(&argmin);
        s.d_q(b) = argmin == i ? -scale : T(0);
        if (argmin == i) q_sum += s.policy_q(i, b);
      }
    }
    if (sale_) {
      sale_->add_action_gradient(s.sale, i, s.d_q, s.d_action);
    } else {
      critics_.add_action_gradient(s.critics, i, s.d_q, s.d_action);
    }
  }
  // Under SALE: the second path of a~ to Q, through zsa = g~(zs, a~).
  if (sale_) sale_->finish_action_gradient(s.sale, s.d_action);
  s.actor_loss = scale * (alpha_value * s.log_prob.sum() - q_sum);

  // dL/dtheta through a~ (dL/da~ from the critics) and through log pi
  // (dL/dlog pi = alpha / batch); the critics' parameters are not touched.
  if (sale_) {
    const MatrixT<T>& out = s.sale.actor.body.output();
    if (gaussian()) {
      ensure_shape(s.d_log_prob, 1, n);
      s.d_log_prob.setConstant(alpha_value * scale);
      squashed_gaussian_output_gradient(out, config_.act_dim, static_cast<T>(config_.log_std_min),
                                        static_cast<T>(config_.log_std_max), s.policy_sample, s.d_action,
                                        s.d_log_prob);
      sale_->actor_backward(s.sale, s.policy_sample.d_output);
    } else {
      s.d_output = s.d_action.cwiseProduct((T(1) - s.policy_action.array().square()).matrix());
      sale_->actor_backward(s.sale, s.d_output);
    }
  } else if (gaussian()) {
    ensure_shape(s.d_log_prob, 1, n);
    s.d_log_prob.setConstant(alpha_value * scale);
    gaussian_->backward_into(s.policy_sample, s.d_action, s.d_log_prob, s.actor_gradients, /*accumulate=*/false);
  } else {
    deterministic_->backward_into(s.policy_tape, s.policy_action, s.d_action, s.d_output, s.actor_gradients,
                                  /*accumulate=*/false);
  }
}

// Line 6: one Adam step of the actor on the sum of the slices' gradients.
// Keeps the batch's log pi(a~|s) from before the step for the temperature.
template <typename T>
void BasicLearner<T>::actor_step() {
  last_actor_loss_ = 0;
  ensure_shape(log_prob_, 1, config_.batch_size);
  for (const auto& slice : slices_) {
    last_actor_loss_ += slice.actor_loss;
    log_prob_.middleCols(slice.begin, slice.log_prob.cols()) = slice.log_prob;
  }
  last_mean_log_prob_ = log_prob_.mean();
  if (sale_) {
    gradient_steps_->step(SalePartSteps<T>(*sale_, SaleGroup::kActor, sale_actor_optimizers_, slices_));
    return;
  }
  gradient_steps_->step(ActorNetwork<T>(actor_network(), actor_optimizer_, slices_));
}

// Line 6, the temperature loss -log_alpha mean_b (log pi(a~_b|s_b) +
// target_entropy) and its derivative in log_alpha.
template <typename T>
T BasicLearner<T>::temperature_loss_and_gradient(const RowVectorT<T>& log_prob, T* d_log_alpha) const {
  const T mean_term = log_prob.mean() + static_cast<T>(config_.target_entropy);
  if (d_log_alpha != nullptr) *d_log_alpha = -mean_term;
  return -log_alpha_(0) * mean_term;
}

// Line 6: one Adam step of log_alpha.
template <typename T>
void BasicLearner<T>::temperature_step() {
  temperature_loss_and_gradient(log_prob_, &d_log_alpha_(0));
  if (!std::isfinite(d_log_alpha_(0))) throw DivergenceError("log_alpha", "its gradient is not finite");
  alpha_optimizer_.step(log_alpha_, d_log_alpha_);
  if (!std::isfinite(alpha())) {
    throw DivergenceError("log_alpha", "it reached " + std::to_string(log_alpha_(0)) + ", a temperature of " +
                                           non_finite_name(alpha()));
  }
}

// f(target, network) for every target network and the network it follows
// (each critic's target, the actor target if any), on the gradient steps'
// team: Polyak averaging and the hard refresh walk the same pairs.
template <typename T>
template <typename F>
void BasicLearner<T>::for_each_target(F&& f) {
  if (sale_) {
    // Part by part: critic i's part p at 2 i + p, then the actor target's.
    SaleModel<T>& m = *sale_;
    const int critic_parts = 2 * m.num_critics();
    auto each = [&m, &f, critic_parts](int i) {
      if (i < critic_parts) {
        f(m.critic_target(i / 2).part(i % 2), m.critic(i / 2).part(i % 2));
      } else {
        f(m.actor_target()->part(i - critic_parts), m.actor().part(i - critic_parts));
      }
    };
    gradient_steps_->for_each_network(critic_parts + (m.actor_target() ? m.actor().num_parts() : 0), each);
    return;
  }
  Mlp<T>* actor_target = actor_target_network();
  auto each = [this, &f, actor_target](int i) {
    if (i < critics_.size()) {
      f(critics_.target(i), critics_.critic(i));
    } else {
      f(*actor_target, actor_network());
    }
  };
  gradient_steps_->for_each_network(critics_.size() + (actor_target ? 1 : 0), each);
}

// Line 6, Polyak averaging: Q'_k <- tau Q_k + (1 - tau) Q'_k for every
// critic, pi' <- tau pi + (1 - tau) pi' for the actor target.
template <typename T>
void BasicLearner<T>::update_target_networks() {
  const T tau = static_cast<T>(config_.tau);
  for_each_target([tau](Mlp<T>& target, const Mlp<T>& network) { polyak_average(target, network, tau); });
}

// Every target_refresh_interval updates: under target_update hard (TD7)
// every target network becomes a copy of its network; under SALE the
// encoders' copies move on; under target_clip the clip takes the range of
// the targets seen so far.
template <typename T>
void BasicLearner<T>::refresh_targets() {
  if (config_.target_update == TargetUpdate::kHard) {
    for_each_target([](Mlp<T>& target, const Mlp<T>& network) { copy_parameters(target, network); });
  }
  // SALE: the fixed target encoder <- the fixed encoder <- the encoder,
  // under either target update (TD7's).
  if (sale_) sale_->refresh_encoders();
  if (config_.target_clip) {
    clip_.lo = clip_.seen_lo;
    clip_.hi = clip_.seen_hi;
  }
}

// The members defined here that other files call (learner.cpp instantiates
// the rest of the class).
template UpdateStats<float> BasicLearner<float>::update(const Batch<float>&);
template UpdateStats<double> BasicLearner<double>::update(const Batch<double>&);
template void BasicLearner<float>::slice_target(LearnerSlice<float>&) const;
template void BasicLearner<double>::slice_target(LearnerSlice<double>&) const;
template void BasicLearner<float>::slice_critic_loss(LearnerSlice<float>&, float) const;
template void BasicLearner<double>::slice_critic_loss(LearnerSlice<double>&, double) const;
template void BasicLearner<float>::slice_actor_loss(LearnerSlice<float>&, float) const;
template void BasicLearner<double>::slice_actor_loss(LearnerSlice<double>&, double) const;
template float BasicLearner<float>::temperature_loss_and_gradient(const RowVectorT<float>&, float*) const;
template double BasicLearner<double>::temperature_loss_and_gradient(const RowVectorT<double>&, double*) const;

}  // namespace opac
