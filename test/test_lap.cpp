// TD7's parts that are options of the one rule, without SALE: LAP's Huber
// critic loss (finite differences in double), its TD errors for the
// priorities, the target clip and the hard target refresh, and their
// state through save and load; the trainer's resume under them is in
// test_trainer (ResumeUnderTd7sParts).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "gradient_check.hpp"
#include "opac/learner/critic_ensemble.hpp"
#include "opac/learner/learner.hpp"
#include "opac/learner/learner_config.hpp"
#include "opac/util/random.hpp"

namespace opac {
namespace {

using Mat = MatrixT<double>;
using Vec = VectorT<double>;
using Row = RowVectorT<double>;
using namespace gradient_check;

constexpr int kObs = 3;
constexpr int kAct = 2;
constexpr int kBatch = 6;

Mat critic_values(const CriticEnsemble<double>& critics, const Mat& obs, const Mat& act) {
  Mat q(critics.size(), obs.cols());
  Mat input(kObs + kAct, obs.cols());
  input.topRows(kObs) = obs;
  input.bottomRows(kAct) = act;
  for (int i = 0; i < critics.size(); ++i) {
    MlpTape<double> tape;
    tape.input() = input;
    critics.critic(i).forward(tape);
    q.row(i) = tape.output();
  }
  return q;
}

// sum_k mean_b huber(Q_k - y) with TD7's threshold k: 0.5 d^2 inside, k |d| beyond.
double naive_huber_loss(const Mat& q, const Row& y, double k) {
  double loss = 0;
  for (Eigen::Index i = 0; i < q.rows(); ++i) {
    for (Eigen::Index b = 0; b < q.cols(); ++b) {
      const double d = std::abs(q(i, b) - y(b));
      loss += (d < k ? 0.5 * d * d : k * d) / static_cast<double>(q.cols());
    }
  }
  return loss;
}

TEST(LapCriticLoss, HuberLossItsGradientsAndTheTdErrorsMatchTheirDefinitions) {
  CriticEnsemble<double> critics(2, kObs, kAct, {8, 8});
  Random rng(5);
  critics.initialize(rng);
  const Mat obs = random_normal(rng, kObs, kBatch), act = random_normal(rng, kAct, kBatch, 0.5);
  // Targets on both sides of the threshold: some TD errors inside 1, some far beyond.
  Row y = random_normal(rng, 1, kBatch, 0.3);
  y(1) += 4.0;
  y(4) -= 3.0;
  CriticWorkspace<double> ws = critics.make_workspace();
  const CriticLoss huber{true, 1.0};
  Row td_max;
  const auto loss = [&]() { return critics.loss_and_gradients(ws, obs, act, y, 1.0 / kBatch, huber, &td_max); };
  const double value = loss();
  const Mat q = critic_values(critics, obs, act);
  EXPECT_NEAR(value, naive_huber_loss(q, y, 1.0), 1e-12);
  int inside = 0, beyond = 0;
  for (Eigen::Index b = 0; b < kBatch; ++b) {
    const double expected = std::max(std::abs(q(0, b) - y(b)), std::abs(q(1, b) - y(b)));
    EXPECT_NEAR(td_max(b), expected, 1e-12) << b;
    for (int i = 0; i < 2; ++i) (std::abs(q(i, b) - y(b)) < 1.0 ? inside : beyond) += 1;
  }
  EXPECT_GT(inside, 0);
  EXPECT_GT(beyond, 0);
  std::vector<Vec> analytic = ws.gradients;
  for (int i = 0; i < critics.size(); ++i) {
    const Vec numeric = numeric_gradient(critics.critic(i).edit_parameters().values(), loss);
    EXPECT_TRUE(gradients_match(analytic[i], numeric)) << "critic " << i;
  }
  // The squared loss is unchanged by the option's existence.
  CriticWorkspace<double> plain = critics.make_workspace();
  const double squared = critics.loss_and_gradients(plain, obs, act, y, 1.0 / kBatch);
  double naive = 0;
  for (int i = 0; i < 2; ++i) naive += (q.row(i) - y).squaredNorm() / kBatch;
  EXPECT_NEAR(squared, naive, 1e-12);
}

LearnerConfig td7_parts(const std::string& preset) {
  LearnerConfig c = LearnerConfig::preset_config(preset, kObs, kAct);
  c.hidden = {8, 8};
  c.batch_size = kBatch;
  c.replay = ReplayKind::kLap;
  c.target_clip = true;
  c.target_update = TargetUpdate::kHard;
  c.target_refresh_interval = 3;
  return c;
}

Batch<double> random_batch(Random& rng) {
  Batch<double> b;
  b.obs = random_normal(rng, kObs, kBatch);
  b.action = random_normal(rng, kAct, kBatch, 0.5).cwiseMax(-1.0).cwiseMin(1.0);
  b.reward = random_normal(rng, 1, kBatch, 1.0);
  b.next_obs = random_normal(rng, kObs, kBatch);
  b.done = Row::Zero(kBatch);
  return b;
}

TEST(Td7Parts, TheClipStartsAtZeroAndTakesTheTargetsRangeAtEachRefresh) {
  BasicLearner<double> learner(td7_parts("td3"));
  Random rng(8);
  // Before the first refresh the bootstrapped value is clipped to [0, 0]: y = r.
  const Batch<double> batch = random_batch(rng);
  Row y;
  learner.compute_target(batch, Mat::Zero(kAct, kBatch), random_normal(rng, kAct, kBatch), y);
  EXPECT_TRUE(y.isApprox(batch.reward, 0.0)) << y << " vs " << batch.reward;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (int k = 1; k <= 6; ++k) {
    const Batch<double> b = random_batch(rng);
    const UpdateStats<double> stats = learner.update(b);
    EXPECT_EQ(stats.refreshed, k % 3 == 0) << k;
    const TargetClipRange& r = learner.target_clip_range();
    EXPECT_LE(r.seen_lo, r.seen_hi);
    EXPECT_LE(r.seen_lo, lo);  // a running range, never narrower
    EXPECT_GE(r.seen_hi, hi);
    lo = r.seen_lo;
    hi = r.seen_hi;
    if (k % 3 == 0) {
      EXPECT_EQ(r.lo, r.seen_lo);
      EXPECT_EQ(r.hi, r.seen_hi);
    }
    // The TD errors of the batch, for LAP: one a transition, none negative.
    ASSERT_EQ(learner.last_td_errors().cols(), kBatch);
    EXPECT_GE(learner.last_td_errors().minCoeff(), 0.0);
  }
  EXPECT_LT(learner.target_clip_range().lo, learner.target_clip_range().hi);
}

TEST(Td7Parts, HardTargetsAreCopiesAtEachRefreshAndStillBetween) {
  for (const char* preset : {"td3", "opac_mean"}) {
    SCOPED_TRACE(preset);
    BasicLearner<double> learner(td7_parts(preset));
    Random rng(9);
    const auto targets = [&] {
      std::vector<Vec> out;
      for (int i = 0; i < learner.critics().size(); ++i) out.push_back(learner.critics().target(i).parameters());
      out.push_back(learner.actor_target_network()->parameters());
      return out;
    };
    const auto networks = [&] {
      std::vector<Vec> out;
      for (int i = 0; i < learner.critics().size(); ++i) out.push_back(learner.critics().critic(i).parameters());
      out.push_back(learner.actor_network().parameters());
      return out;
    };
    std::vector<Vec> before = targets();
    for (int k = 1; k <= 6; ++k) {
      learner.update(random_batch(rng));
      const std::vector<Vec> now = targets();
      if (k % 3 == 0) {
        EXPECT_EQ(now, networks()) << "update " << k;  // bit for bit
      } else {
        EXPECT_EQ(now, before) << "update " << k;  // untouched between refreshes (no Polyak)
      }
      before = now;
    }
  }
}

TEST(Td7Parts, TheStateCarriesTheClipAndAnotherLearnerRefusesIt) {
  BasicLearner<double> a(td7_parts("td3"));
  Random rng(10);
  for (int k = 0; k < 4; ++k) a.update(random_batch(rng));
  const std::vector<uint8_t> bytes = a.save_state();
  BasicLearner<double> b(td7_parts("td3"));
  b.load_state(bytes);
  EXPECT_EQ(b.target_clip_range().lo, a.target_clip_range().lo);
  EXPECT_EQ(b.target_clip_range().hi, a.target_clip_range().hi);
  EXPECT_EQ(b.target_clip_range().seen_lo, a.target_clip_range().seen_lo);
  EXPECT_EQ(b.save_state(), bytes);
  // The next updates agree bit for bit.
  Random r1(3), r2(3);
  for (int k = 0; k < 4; ++k) {
    const UpdateStats<double> sa = a.update(random_batch(r1)), sb = b.update(random_batch(r2));
    EXPECT_EQ(sa.critic_loss, sb.critic_loss);
    EXPECT_EQ(a.last_td_errors(), b.last_td_errors());
  }
  // A learner without the clip reads no clip: the state does not fit it.
  LearnerConfig plain = td7_parts("td3");
  plain.target_clip = false;
  BasicLearner<double> c(plain);
  const std::vector<uint8_t> before = c.save_state();
  EXPECT_THROW(c.load_state(bytes), std::runtime_error);
  EXPECT_EQ(c.save_state(), before);
}

}  // namespace
}  // namespace opac
