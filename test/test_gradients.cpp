// Finite-difference checks (double precision) of the learner's gradient code:
// the critic loss, the actor loss through the critics into the actor for the
// three kinds of preset, the Gaussian actor's backward pass on its own, its
// log-probability, the temperature loss, and the target y of compute_target.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "opac/nn/mlp.hpp"
#include "opac/learner/actors.hpp"
#include "opac/learner/critic_ensemble.hpp"
#include "opac/learner/learner.hpp"
#include "opac/learner/learner_config.hpp"
#include "opac/learner/replay_buffer.hpp"
#include "opac/util/random.hpp"
#include "gradient_check.hpp"
#include "learner_probe.hpp"

namespace opac {
namespace {

using Mat = MatrixT<double>;
using Vec = VectorT<double>;
using Row = RowVectorT<double>;
using namespace gradient_check;
using Probe = LearnerProbe<double>;

constexpr int kObs = 3;
constexpr int kAct = 2;
constexpr int kBatch = 5;


Mat forward(const Mlp<double>& net, const Mat& input) {
  MlpTape<double> tape;
  tape.input() = input;
  net.forward(tape);
  return tape.output();
}

// Adds N(0, scale^2) draws to every parameter of `net`.
void perturb(Mlp<double>& net, Random& rng, double scale) {
  net.edit_parameters().values() += random_normal(rng, net.parameters().size(), 1, scale);
}

Mat concat_rows(const Mat& top, const Mat& bottom) {
  Mat m(top.rows() + bottom.rows(), top.cols());
  m.topRows(top.rows()) = top;
  m.bottomRows(bottom.rows()) = bottom;
  return m;
}


// ---------------------------------------------------------------------------
// Naive reference computations, written from docs/design.md, not from the code.
// ---------------------------------------------------------------------------

struct NaivePolicy {
  Mat mean, log_std, std, u, action;
  Row log_prob;
};

// Tanh-squashed Gaussian with log-std squashed into [lo, hi] by tanh:
//   log_std = lo + (hi - lo) (tanh(z) + 1) / 2,  u = mean + std eps,  a = tanh(u),
//   log pi = sum_k [log N(u; mean, std) - log(1 - tanh(u)^2)],
// the correction taken directly (fine for moderate |u|).
NaivePolicy naive_gaussian(const Mlp<double>& net, const Mat& obs, const Mat& eps, double lo, double hi) {
  const Mat out = forward(net, obs);
  const Eigen::Index act = eps.rows(), n = eps.cols();
  NaivePolicy p;
  p.mean = out.topRows(act);
  p.log_std.resize(act, n);
  p.std.resize(act, n);
  p.u.resize(act, n);
  p.action.resize(act, n);
  p.log_prob = Row::Zero(n);
  for (Eigen::Index b = 0; b < n; ++b) {
    for (Eigen::Index k = 0; k < act; ++k) {
      const double ls = lo + 0.5 * (hi - lo) * (std::tanh(out(act + k, b)) + 1.0);
      const double sd = std::exp(ls);
      const double mu = p.mean(k, b);
      const double u = mu + sd * eps(k, b);
      const double z = (u - mu) / sd;
      const double log_normal = -0.5 * z * z - std::log(sd) - 0.5 * std::log(2.0 * M_PI);
      const double t = std::tanh(u);
      p.log_std(k, b) = ls;
      p.std(k, b) = sd;
      p.u(k, b) = u;
      p.action(k, b) = t;
      p.log_prob(b) += log_normal - std::log(1.0 - t * t);
    }
  }
  return p;
}

LearnerConfig small_config(const std::string& preset, uint64_t seed) {
  LearnerConfig c = LearnerConfig::preset_config(preset, kObs, kAct);
  c.hidden = {8, 8};
  c.batch_size = kBatch;
  c.seed = seed;
  return c;
}

int policy_critic_count(const LearnerConfig& c) {
  return c.policy_critics == PolicyCritics::kFirst ? 1 : c.num_critics;
}

// The action the actor loss uses: a reparameterised sample of pi, or tanh(mu(s)).
Mat naive_policy_action(const BasicLearner<double>& learner, const Mat& obs, const Mat& noise, Row* log_prob) {
  const LearnerConfig& c = learner.config();
  if (c.actor_kind == ActorKind::kGaussian) {
    const NaivePolicy p = naive_gaussian(learner.actor_network(), obs, noise, c.log_std_min, c.log_std_max);
    if (log_prob != nullptr) *log_prob = p.log_prob;
    return p.action;
  }
  if (log_prob != nullptr) *log_prob = Row::Zero(obs.cols());
  return forward(learner.actor_network(), obs).array().tanh().matrix();
}

// q(i, b) = Q_i(obs_b, act_b) for the first `count` online critics.
Mat naive_critic_values(const BasicLearner<double>& learner, int count, const Mat& obs, const Mat& act) {
  Mat q(count, obs.cols());
  for (int i = 0; i < count; ++i) q.row(i) = forward(learner.critics().critic(i), concat_rows(obs, act));
  return q;
}

// docs/design.md: OPAC mean(alpha log pi - Q_1), SAC mean(alpha log pi - min_i Q_i),
// TD3 -mean Q_1(s, mu(s)).
double naive_actor_loss(const BasicLearner<double>& learner, const Mat& obs, const Mat& noise) {
  Row log_prob;
  const Mat action = naive_policy_action(learner, obs, noise, &log_prob);
  const Mat q = naive_critic_values(learner, policy_critic_count(learner.config()), obs, action);
  double loss = 0;
  for (Eigen::Index b = 0; b < obs.cols(); ++b) loss += learner.alpha() * log_prob(b) - q.col(b).minCoeff();
  return loss / static_cast<double>(obs.cols());
}

}  // namespace

// ---------------------------------------------------------------------------
// (a) Critic loss sum_i mean_b (Q_i - y)^2
// ---------------------------------------------------------------------------

class CriticGradients : public ::testing::Test {
 protected:
  CriticGradients() : critics(3, kObs, kAct, {8, 8}), passes(critics), rng(17) {
    critics.initialize(rng);
    obs = random_normal(rng, kObs, kBatch);
    act = random_normal(rng, kAct, kBatch, 0.5);
    y = random_normal(rng, 1, kBatch, 2.0);
  }

  double naive_loss() const {
    double loss = 0;
    for (int i = 0; i < critics.size(); ++i) {
      const Mat q = forward(critics.critic(i), concat_rows(obs, act));
      loss += (q - y).squaredNorm() / kBatch;
    }
    return loss;
  }

  CriticEnsemble<double> critics;
  CriticPasses<double> passes;  // on the critics above
  Random rng;
  Mat obs, act;
  Row y;
};

TEST_F(CriticGradients, LossAndEveryCriticsGradientsMatchFiniteDifferences) {
  // Stale values in the gradients must be replaced, not added to.
  for (int i = 0; i < critics.size(); ++i) critics.critic(i).gradients().setConstant(7.0);
  const double loss = passes.loss_and_gradients(obs, act, y);
  EXPECT_NEAR(loss, naive_loss(), 1e-12 * std::abs(loss));
  EXPECT_GT(loss, 0.1);

  std::vector<Vec> analytic;
  for (int i = 0; i < critics.size(); ++i) analytic.push_back(critics.critic(i).gradients());
  const auto f = [&]() { return passes.loss_and_gradients(obs, act, y); };
  for (int i = 0; i < critics.size(); ++i) {
    const Vec numeric = numeric_gradient(critics.critic(i).edit_parameters().values(), f);
    EXPECT_TRUE(gradients_match(analytic[i], numeric)) << "critic " << i;
    EXPECT_GT(analytic[i].norm(), 0.01) << "critic " << i;
  }
  // The critics differ, and so do their gradients.
  EXPECT_GT((analytic[0] - analytic[1]).norm(), 1e-3);
  // The target critics are not touched.
  for (int i = 0; i < critics.size(); ++i) {
    EXPECT_GT((critics.target(i).parameters() - critics.target((i + 1) % 3).parameters()).norm(), 0.1);
    EXPECT_EQ(critics.target(i).gradients().squaredNorm(), 0.0);
  }
}

// The workspace form with a scale: two column slices with scale 1 / (whole
// batch) add up to the whole batch's loss and gradients (what the threaded
// update relies on).
TEST_F(CriticGradients, SlicesWithScaleAddUpToTheWholeBatch) {
  const double loss = passes.loss_and_gradients(obs, act, y);
  std::vector<Vec> whole;
  for (int i = 0; i < critics.size(); ++i) whole.push_back(critics.critic(i).gradients());

  CriticWorkspace<double> ws_a = critics.make_workspace(), ws_b = critics.make_workspace();
  const double scale = 1.0 / kBatch;
  const double loss_a = critics.loss_and_gradients(ws_a, obs.leftCols(2), act.leftCols(2), y.leftCols(2), scale);
  const double loss_b = critics.loss_and_gradients(ws_b, obs.rightCols(3), act.rightCols(3), y.rightCols(3), scale);
  EXPECT_NEAR(loss_a + loss_b, loss, 1e-12 * loss);
  for (int i = 0; i < critics.size(); ++i) {
    EXPECT_TRUE(gradients_match(Vec(ws_a.gradients[i] + ws_b.gradients[i]), whole[i], 1e-12, 1e-14)) << i;
  }
}

// dQ_i/da through add_action_gradient, for every critic.
TEST_F(CriticGradients, ActionGradientMatchesFiniteDifferences) {
  Mat q;
  passes.evaluate_for_policy(3, obs, act, q);
  ASSERT_EQ(q.rows(), 3);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR((q.row(i) - forward(critics.critic(i), concat_rows(obs, act))).norm(), 0.0, 1e-13);
  }
  const std::vector<Vec> params_before = {critics.critic(0).gradients(), critics.critic(1).gradients(),
                                          critics.critic(2).gradients()};
  for (int i = 0; i < 3; ++i) {
    const Row d_q = random_normal(rng, 1, kBatch);
    passes.evaluate_for_policy(3, obs, act, q);
    const Mat start = random_normal(rng, kAct, kBatch);
    Mat d_action = start;  // add_action_gradient adds
    passes.add_action_gradient(i, d_q, d_action);
    const auto f = [&]() { return d_q.dot(forward(critics.critic(i), concat_rows(obs, act)).row(0)); };
    EXPECT_TRUE(gradients_match(Mat(d_action - start), numeric_gradient(act, f))) << "critic " << i;
    EXPECT_GT((d_action - start).norm(), 1e-3);
  }
  for (int i = 0; i < 3; ++i) EXPECT_EQ(critics.critic(i).gradients(), params_before[i]);
}

// ---------------------------------------------------------------------------
// (b) Actor loss through the critics into the actor
// ---------------------------------------------------------------------------

class ActorLoss : public ::testing::Test {
 protected:
  void set_up(const std::string& preset, uint64_t seed) {
    learner.emplace(small_config(preset, seed));
    Random rng(seed + 1000);
    obs = random_normal(rng, kObs, kBatch);
    noise = random_normal(rng, kAct, kBatch);
    set_log_alpha(*learner, std::log(0.3));
  }

  // Checks the loss value against the naive formula, log pi against the
  // naive log-probability, and the actor gradients against finite differences
  // of actor_loss_and_gradients with the same noise.
  void check_against_finite_differences() {
    BasicLearner<double>& l = *learner;
    l.actor_network().gradients().setConstant(5.0);  // stale values must be replaced
    const double loss = l.actor_loss_and_gradients(obs, noise);
    const Vec analytic = l.actor_network().gradients();
    EXPECT_NEAR(loss, naive_actor_loss(l, obs, noise), 1e-12 * (1 + std::abs(loss)));
    Row log_prob;
    naive_policy_action(l, obs, noise, &log_prob);
    ASSERT_EQ(Probe::last_log_prob(l).cols(), kBatch);
    for (int b = 0; b < kBatch; ++b) EXPECT_NEAR(Probe::last_log_prob(l)(b), log_prob(b), 1e-11) << b;

    // Calling again gives the same gradients (zeroed, then filled).
    l.actor_loss_and_gradients(obs, noise);
    EXPECT_TRUE(gradients_match(l.actor_network().gradients(), analytic, 1e-14, 1e-16));

    const auto f = [&]() { return l.actor_loss_and_gradients(obs, noise); };
    EXPECT_TRUE(gradients_match(analytic, numeric_gradient(l.actor_network().edit_parameters().values(), f)));
    EXPECT_GT(analytic.norm(), 1e-3);
  }

  // The actor's gradient for obs and noise with the networks as they are now.
  Vec gradient() {
    learner->actor_loss_and_gradients(obs, noise);
    return learner->actor_network().gradients();
  }

  std::optional<BasicLearner<double>> learner;
  Mat obs, noise;
};

TEST_F(ActorLoss, OpacMeanMatchesFiniteDifferences) {
  set_up("opac_mean", 101);
  ASSERT_EQ(learner->critics().size(), 3);
  ASSERT_NEAR(learner->alpha(), 0.3, 1e-15);
  check_against_finite_differences();

  // The entropy term matters: the gradient at alpha = 0.3 is not the one at alpha ~ 0.
  const Vec with_entropy = gradient();
  set_log_alpha(*learner, -100.0);
  const Vec without_entropy = gradient();
  EXPECT_GT((with_entropy - without_entropy).norm(), 1e-2 * with_entropy.norm());
}

TEST_F(ActorLoss, OpacMeanUsesOnlyTheFirstCritic) {
  set_up("opac_mean", 102);
  const Vec reference = gradient();
  const double loss = learner->actor_loss_and_gradients(obs, noise);
  Random rng(5);
  for (int i = 1; i < 3; ++i) perturb(learner->critics().critic(i), rng, 0.5);
  EXPECT_EQ(gradient(), reference);
  EXPECT_EQ(learner->actor_loss_and_gradients(obs, noise), loss);
  perturb(learner->critics().critic(0), rng, 0.5);
  EXPECT_GT((gradient() - reference).norm(), 1e-4);
}

TEST_F(ActorLoss, SacMinOfTwoCriticsMatchesFiniteDifferences) {
  set_up("sac", 103);
  ASSERT_EQ(learner->critics().size(), 2);
  ASSERT_EQ(learner->config().policy_critics, PolicyCritics::kMin);
  // Shift critic 2's output so that each critic is the minimum for some
  // samples, with no near-ties (the minimum is not differentiable at a tie).
  const Mat action = naive_policy_action(*learner, obs, noise, nullptr);
  Mat q = naive_critic_values(*learner, 2, obs, action);
  std::vector<double> diff(kBatch);
  for (int b = 0; b < kBatch; ++b) diff[b] = q(1, b) - q(0, b);
  std::sort(diff.begin(), diff.end());
  Mlp<double>& second = learner->critics().critic(1);
  second.edit_parameters().bias(second.num_layers() - 1)(0) -= 0.5 * (diff[1] + diff[2]);
  q = naive_critic_values(*learner, 2, obs, action);
  int second_is_min = 0;
  double gap = 1e300;
  for (int b = 0; b < kBatch; ++b) {
    second_is_min += q(1, b) < q(0, b);
    gap = std::min(gap, std::abs(q(1, b) - q(0, b)));
  }
  ASSERT_EQ(second_is_min, 2);
  ASSERT_GT(gap, 1e-4);
  check_against_finite_differences();
}

// With critic 2 far below critic 1 everywhere, the actor's gradient goes
// through critic 2 only; far above, through critic 1 only.
TEST_F(ActorLoss, SacRoutesTheGradientThroughTheArgminCritic) {
  set_up("sac", 104);
  Random rng(6);
  for (const double offset : {-1e3, 1e3}) {
    Mlp<double>& second = learner->critics().critic(1);
    const double saved_bias = second.bias(second.num_layers() - 1)(0);
    second.edit_parameters().bias(second.num_layers() - 1)(0) += offset;
    const int argmin = offset < 0 ? 1 : 0;
    const Vec reference = gradient();
    Mlp<double>& other = learner->critics().critic(1 - argmin);
    Mlp<double>& min_critic = learner->critics().critic(argmin);
    const Vec saved_other = other.parameters();
    const Vec saved_min = min_critic.parameters();

    // The other critic's weights do not matter...
    perturb(other, rng, 0.3);
    EXPECT_EQ(gradient(), reference) << "offset " << offset;
    other.set_parameters(saved_other);
    // ...the argmin critic's do.
    perturb(min_critic, rng, 0.3);
    EXPECT_GT((gradient() - reference).norm(), 1e-4) << "offset " << offset;
    min_critic.set_parameters(saved_min);
    second.edit_parameters().bias(second.num_layers() - 1)(0) = saved_bias;
  }
}

TEST_F(ActorLoss, Td3DeterministicActorMatchesFiniteDifferences) {
  set_up("td3", 105);
  ASSERT_EQ(learner->config().actor_kind, ActorKind::kDeterministic);
  EXPECT_EQ(learner->alpha(), 0.0);  // no entropy term, whatever log_alpha holds
  check_against_finite_differences();
  for (int b = 0; b < kBatch; ++b) EXPECT_EQ(Probe::last_log_prob(*learner)(b), 0.0);

  // The noise is ignored by the deterministic actor; only Q_1 is used.
  const Vec reference = gradient();
  const Mat other_noise = 3.0 * noise;
  learner->actor_loss_and_gradients(obs, other_noise);
  EXPECT_EQ(learner->actor_network().gradients(), reference);
  Random rng(7);
  perturb(learner->critics().critic(1), rng, 0.5);
  EXPECT_EQ(gradient(), reference);
}

// ---------------------------------------------------------------------------
// (c) GaussianActor::backward on its own, and (d) its log-probability
// ---------------------------------------------------------------------------

class GaussianActorTest : public ::testing::Test {
 protected:
  static constexpr int kN = 6;
  GaussianActorTest() : actor(kObs, kAct, {8, 8}, -5.0, 2.0), rng(23) {
    actor.network().initialize(rng);
    obs = random_normal(rng, kObs, kN);
    eps = random_normal(rng, kAct, kN);
    w_action = random_normal(rng, kAct, kN);
    w_log_prob = random_normal(rng, 1, kN);
  }

  GaussianSample<double> run() const {
    GaussianSample<double> s;
    s.tape.input() = obs;
    s.noise = eps;
    actor.sample(s);
    return s;
  }

  // L = sum(W_a .* action) + sum(w_l .* log_prob)
  double loss() const {
    const GaussianSample<double> s = run();
    return w_action.cwiseProduct(s.action).sum() + w_log_prob.dot(s.log_prob);
  }

  // Moves the means to about `mean0` (dimension 0) and `mean1` (dimension 1).
  void shift_means(double mean0, double mean1) {
    Mlp<double>::ParameterEdit edit = actor.network().edit_parameters();
    const int last = actor.network().num_layers() - 1;
    edit.weight(last).topRows(kAct) *= 0.1;
    edit.bias(last)(0) = mean0;
    edit.bias(last)(1) = mean1;
  }

  void check_backward(double h = kStep) {
    const Vec start = random_normal(rng, actor.network().parameters().size(), 1);
    actor.network().gradients() = start;  // backward adds
    GaussianSample<double> s = run();
    actor.backward(s, w_action, w_log_prob);
    const Vec analytic = actor.network().gradients() - start;
    const auto f = [&]() { return loss(); };
    EXPECT_TRUE(gradients_match(analytic, numeric_gradient(actor.network().edit_parameters().values(), f, h)));
    EXPECT_GT(analytic.norm(), 1e-2);

    // backward_into adds the same into another buffer.
    GaussianSample<double> s2 = run();
    Vec buffer = start;
    const GaussianActor<double>& const_actor = actor;
    const_actor.backward_into(s2, w_action, w_log_prob, buffer);
    EXPECT_TRUE(gradients_match(Vec(buffer - start), analytic, 1e-12, 1e-14));
  }

  GaussianActor<double> actor;
  Random rng;
  Mat obs, eps, w_action;
  Row w_log_prob;
};

TEST_F(GaussianActorTest, BackwardMatchesFiniteDifferences) {
  const GaussianSample<double> s = run();
  ASSERT_LT(s.mean.cwiseAbs().maxCoeff() + 3 * s.std.maxCoeff() * eps.cwiseAbs().maxCoeff(), 50.0);
  check_backward();
}

TEST_F(GaussianActorTest, BackwardOfActionTermAloneAndLogProbTermAlone) {
  const Mat w_action_saved = w_action;
  w_log_prob.setZero();
  check_backward();
  w_action.setZero();
  w_log_prob = random_normal(rng, 1, kN);
  check_backward();
  w_action = w_action_saved;
}

// |u| around 3-4: the tanh correction, 2 tanh(u) per unit of dL/dlog_prob,
// dominates d_u over (1 - tanh(u)^2) dL/da.
TEST_F(GaussianActorTest, BackwardMatchesFiniteDifferencesForLargeU) {
  shift_means(3.5, -4.0);
  const NaivePolicy p = naive_gaussian(actor.network(), obs, eps, -5.0, 2.0);
  for (int b = 0; b < kN; ++b) {
    ASSERT_GT(p.u(0, b), 2.5) << b;
    ASSERT_LT(p.u(1, b), -2.5) << b;
  }
  check_backward();
}

// |u| around 12: only the log-probability's gradient (the action's is ~1e-10).
TEST_F(GaussianActorTest, BackwardOfLogProbForVeryLargeU) {
  shift_means(12.0, -12.0);
  w_action.setZero();
  // log pi is about 50 here, so a larger step keeps the round-off of the
  // differences down.
  check_backward(1e-5);
}

TEST_F(GaussianActorTest, LogProbEqualsTheDirectFormulaForModerateU) {
  const GaussianSample<double> s = run();
  const NaivePolicy p = naive_gaussian(actor.network(), obs, eps, -5.0, 2.0);
  ASSERT_LT(p.u.cwiseAbs().maxCoeff(), 3.0);
  ASSERT_GT(p.u.cwiseAbs().maxCoeff(), 0.2);
  for (int b = 0; b < kN; ++b) {
    EXPECT_NEAR(s.log_prob(b), p.log_prob(b), 1e-12) << b;
    for (int k = 0; k < kAct; ++k) {
      EXPECT_NEAR(s.mean(k, b), p.mean(k, b), 1e-14);
      EXPECT_NEAR(s.log_std(k, b), p.log_std(k, b), 1e-14);
      EXPECT_NEAR(s.std(k, b), p.std(k, b), 1e-14);
      EXPECT_NEAR(s.action(k, b), p.action(k, b), 1e-14);
      EXPECT_GE(s.log_std(k, b), -5.0);
      EXPECT_LE(s.log_std(k, b), 2.0);
    }
  }
  // Not a tautology: the correction term is a visible part of log pi.
  double correction = 0;
  for (int k = 0; k < kAct; ++k) correction += std::log(1.0 - p.action(k, 0) * p.action(k, 0));
  EXPECT_GT(std::abs(correction), 1e-3);
}

// For large |u| the direct 1 - tanh(u)^2 cancels; compare with the exact
// identity log(1 - tanh(u)^2) = log 4 - 2|u| - 2 log1p(exp(-2|u|)).
TEST_F(GaussianActorTest, LogProbIsStableForLargeU) {
  shift_means(12.0, -15.0);
  const GaussianSample<double> s = run();
  for (int b = 0; b < kN; ++b) {
    double expected = 0;
    for (int k = 0; k < kAct; ++k) {
      const double u = s.mean(k, b) + s.std(k, b) * eps(k, b);
      ASSERT_GT(std::abs(u), 8.0);
      const double log_normal = -0.5 * eps(k, b) * eps(k, b) - s.log_std(k, b) - 0.5 * std::log(2.0 * M_PI);
      const double log_one_minus_tanh2 = std::log(4.0) - 2.0 * std::abs(u) - 2.0 * std::log1p(std::exp(-2.0 * std::abs(u)));
      expected += log_normal - log_one_minus_tanh2;
    }
    ASSERT_TRUE(std::isfinite(s.log_prob(b)));
    EXPECT_NEAR(s.log_prob(b), expected, 1e-10 * std::abs(expected)) << b;
  }
}

TEST(DeterministicActorTest, BackwardMatchesFiniteDifferences) {
  DeterministicActor<double> actor(kObs, kAct, {8, 8});
  Random rng(29);
  actor.network().initialize(rng);
  const Mat obs = random_normal(rng, kObs, 6);
  const Mat w = random_normal(rng, kAct, 6);
  const auto loss = [&]() {
    MlpTape<double> tape;
    tape.input() = obs;
    Mat action;
    actor.forward(tape, action);
    return w.cwiseProduct(action).sum();
  };
  MlpTape<double> tape;
  tape.input() = obs;
  Mat action, scratch;
  actor.forward(tape, action);
  EXPECT_NEAR((action - forward(actor.network(), obs).array().tanh().matrix()).norm(), 0.0, 1e-14);
  const Vec start = random_normal(rng, actor.network().parameters().size(), 1);
  actor.network().gradients() = start;
  actor.backward(tape, action, w, scratch);
  const Vec analytic = actor.network().gradients() - start;
  EXPECT_TRUE(gradients_match(analytic, numeric_gradient(actor.network().edit_parameters().values(), loss)));
  EXPECT_GT(analytic.norm(), 1e-2);
}

// ---------------------------------------------------------------------------
// (e) Temperature loss -log_alpha * mean(log pi + target_entropy)
// ---------------------------------------------------------------------------

TEST(TemperatureLoss, GradientMatchesFiniteDifferenceInLogAlpha) {
  BasicLearner<double> learner(small_config("opac_mean", 31));
  ASSERT_EQ(learner.config().target_entropy, -2.0);
  Random rng(8);
  const Row log_prob = random_normal(rng, 1, kBatch) + Row::Constant(kBatch, 0.7);
  for (const double log_alpha : {std::log(0.3), 0.0, 1.2}) {
    set_log_alpha(learner, log_alpha);
    double d = 0;
    const double loss = learner.temperature_loss_and_gradient(log_prob, &d);
    EXPECT_NEAR(loss, -log_alpha * (log_prob.mean() - 2.0), 1e-14);
    const double h = 1e-6;
    set_log_alpha(learner, log_alpha + h);
    const double lp = learner.temperature_loss_and_gradient(log_prob, nullptr);
    set_log_alpha(learner, log_alpha - h);
    const double lm = learner.temperature_loss_and_gradient(log_prob, nullptr);
    const double numeric = (lp - lm) / (2 * h);
    EXPECT_NEAR(d, numeric, 1e-8 * std::max(1.0, std::abs(numeric)));
    EXPECT_NEAR(d, -(log_prob.mean() - 2.0), 1e-14);
  }
  // Log-probabilities above -target_entropy (entropy too low) push alpha up:
  // a gradient-descent step on log_alpha increases it.
  double d_low_entropy = 0, d_high_entropy = 0;
  learner.temperature_loss_and_gradient(Row::Constant(kBatch, 3.0), &d_low_entropy);
  learner.temperature_loss_and_gradient(Row::Constant(kBatch, -6.0), &d_high_entropy);
  EXPECT_LT(d_low_entropy, 0.0);
  EXPECT_GT(d_high_entropy, 0.0);
}

// ---------------------------------------------------------------------------
// (f) compute_target on a hand-built batch
// ---------------------------------------------------------------------------

class ComputeTarget : public ::testing::Test {
 protected:
  void set_up(const std::string& preset, uint64_t seed) {
    learner.emplace(small_config(preset, seed));
    Random rng(seed + 77);
    // Target networks that differ from the online ones, so that using the
    // wrong network shows.
    for (int i = 0; i < learner->critics().size(); ++i) perturb(learner->critics().target(i), rng, 0.1);
    if (Mlp<double>* target = learner->actor_target_network()) perturb(*target, rng, 0.1);
    // Push action dimension 0 of the acting policy towards +1 so that the
    // final clip to [-1, 1] is exercised.
    Mlp<double>& acting = learner->actor_target_network() != nullptr ? *learner->actor_target_network()
                                                                       : learner->actor_network();
    acting.edit_parameters().bias(acting.num_layers() - 1)(0) += 2.0;

    batch.obs = random_normal(rng, kObs, kBatch);
    batch.action = random_normal(rng, kAct, kBatch, 0.5);
    batch.next_obs = random_normal(rng, kObs, kBatch);
    batch.reward.resize(kBatch);
    batch.reward << 1.5, -0.25, 0.75, 2.0, -1.0;
    batch.done.resize(kBatch);
    batch.done << 0, 1, 0, 0, 1;
    policy_noise.resize(kAct, kBatch);
    policy_noise << 0.3, -1.2, 0.8, 0.05, -0.4,  //
        -0.7, 0.2, 1.5, -0.9, 0.6;
    // Large entries are clipped at c = 0.5 (sigma 0.2 times 4 is 0.8).
    smoothing_noise.resize(kAct, kBatch);
    smoothing_noise << 4.0, -0.5, 1.0, -4.0, 2.0,  //
        -4.0, 0.3, 4.0, -1.0, 0.1;
  }

  // a' as docs/design.md defines it, from the learner's networks.
  Mat expected_target_actions(Row* log_prob) {
    const LearnerConfig& c = learner->config();
    const Mlp<double>& policy = c.actor_target ? *learner->actor_target_network() : learner->actor_network();
    Mat a;
    if (c.actor_kind == ActorKind::kGaussian) {
      const NaivePolicy p = naive_gaussian(policy, batch.next_obs, policy_noise, c.log_std_min, c.log_std_max);
      a = p.action;
      if (log_prob != nullptr) *log_prob = p.log_prob;
    } else {
      a = forward(policy, batch.next_obs).array().tanh().matrix();
      if (log_prob != nullptr) *log_prob = Row::Zero(kBatch);
    }
    if (c.target_noise > 0) {
      for (Eigen::Index i = 0; i < a.size(); ++i) {
        const double smooth = std::clamp(c.target_noise * smoothing_noise.data()[i], -c.target_noise_clip,
                                         c.target_noise_clip);
        a.data()[i] = std::clamp(a.data()[i] + smooth, -1.0, 1.0);
      }
    }
    return a;
  }

  // q(i, b) = Q'_i(s'_b, a'_b) at the target actions the learner reports.
  Mat target_values() const {
    Mat q(learner->critics().size(), kBatch);
    const Mat input = concat_rows(batch.next_obs, Probe::target_actions(*learner));
    for (int i = 0; i < learner->critics().size(); ++i) q.row(i) = forward(learner->critics().target(i), input);
    return q;
  }

  static double mean_of_smaller_two(const Vec& q) {
    std::vector<double> v(q.data(), q.data() + q.size());
    std::sort(v.begin(), v.end());
    return 0.5 * (v[0] + v[1]);
  }

  void check_target_actions(double tol) {
    const Mat expected = expected_target_actions(nullptr);
    const Mat& actual = Probe::target_actions(*learner);
    ASSERT_EQ(actual.rows(), kAct);
    ASSERT_EQ(actual.cols(), kBatch);
    for (Eigen::Index i = 0; i < expected.size(); ++i) EXPECT_NEAR(actual.data()[i], expected.data()[i], tol) << i;
  }

  std::optional<BasicLearner<double>> learner;
  Batch<double> batch;
  Mat policy_noise, smoothing_noise;
};

TEST_F(ComputeTarget, Td3IsExact) {
  set_up("td3", 41);
  Row y;
  learner->compute_target(batch, policy_noise, smoothing_noise, y);
  ASSERT_EQ(y.cols(), kBatch);
  check_target_actions(1e-15);
  const Mat& a = Probe::target_actions(*learner);
  EXPECT_EQ(a.maxCoeff(), 1.0);  // the clip to [-1, 1] took effect somewhere

  const Mat q = target_values();
  for (int b = 0; b < kBatch; ++b) {
    const double expected = batch.reward(b) + 0.99 * (1.0 - batch.done(b)) * std::min(q(0, b), q(1, b));
    EXPECT_DOUBLE_EQ(y(b), expected) << b;
    if (batch.done(b) == 1.0) {
      EXPECT_EQ(y(b), batch.reward(b)) << b;
    } else {
      EXPECT_NE(y(b), batch.reward(b)) << b;
    }
  }
  // The target rule is the minimum: max or mean would differ here.
  double spread = 0;
  for (int b = 0; b < kBatch; ++b) spread = std::max(spread, std::abs(q(0, b) - q(1, b)));
  EXPECT_GT(spread, 1e-3);
}

TEST_F(ComputeTarget, OpacMeanWithAlphaNearZero) {
  set_up("opac_mean", 42);
  set_log_alpha(*learner, -100.0);
  Row y;
  learner->compute_target(batch, policy_noise, smoothing_noise, y);
  check_target_actions(1e-14);
  const Mat q = target_values();
  bool rule_matters = false;
  for (int b = 0; b < kBatch; ++b) {
    const Vec qb = q.col(b);
    const double combined = mean_of_smaller_two(qb);
    std::vector<double> v(qb.data(), qb.data() + 3);
    std::sort(v.begin(), v.end());
    rule_matters |= std::abs(combined - v[0]) > 1e-4 && std::abs(combined - v[1]) > 1e-4;
    const double expected = batch.reward(b) + 0.99 * (1.0 - batch.done(b)) * combined;
    EXPECT_NEAR(y(b), expected, 1e-12) << b;
    if (batch.done(b) == 1.0) {
      EXPECT_EQ(y(b), batch.reward(b)) << b;
    }
  }
  EXPECT_TRUE(rule_matters);  // mean of the smaller two differs from min and median
}

// With alpha = 0.3 the entropy term log pi'(u|s') of the target policy's
// own sample enters; computed here from the target actor directly.
TEST_F(ComputeTarget, OpacMeanWithEntropyTerm) {
  set_up("opac_mean", 43);
  set_log_alpha(*learner, std::log(0.3));
  Row y;
  learner->compute_target(batch, policy_noise, smoothing_noise, y);
  check_target_actions(1e-14);
  Row log_prob;
  expected_target_actions(&log_prob);
  const Mat q = target_values();
  for (int b = 0; b < kBatch; ++b) {
    const double expected =
        batch.reward(b) + 0.99 * (1.0 - batch.done(b)) * (mean_of_smaller_two(q.col(b)) - 0.3 * log_prob(b));
    EXPECT_NEAR(y(b), expected, 1e-10) << b;
    if (batch.done(b) == 1.0) {
      EXPECT_EQ(y(b), batch.reward(b)) << b;
    }
  }
  EXPECT_GT((log_prob.array() * 0.3).abs().maxCoeff(), 1e-2);
}

// SAC: no actor target and no smoothing; a' ~ pi(.|s'), min of two.
TEST_F(ComputeTarget, SacWithEntropyTerm) {
  set_up("sac", 44);
  ASSERT_EQ(learner->actor_target_network(), nullptr);
  set_log_alpha(*learner, std::log(0.3));
  Row y;
  learner->compute_target(batch, policy_noise, smoothing_noise, y);
  check_target_actions(1e-14);
  Row log_prob;
  expected_target_actions(&log_prob);
  const Mat q = target_values();
  for (int b = 0; b < kBatch; ++b) {
    const double expected =
        batch.reward(b) + 0.99 * (1.0 - batch.done(b)) * (std::min(q(0, b), q(1, b)) - 0.3 * log_prob(b));
    EXPECT_NEAR(y(b), expected, 1e-10) << b;
    if (batch.done(b) == 1.0) {
      EXPECT_EQ(y(b), batch.reward(b)) << b;
    }
  }
}

}  // namespace opac

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
