// The value-bias diagnostics (src/training/value_diagnostics.cpp) and their place
// in the trainer (values.csv).
//
//   SoftReturns    G_t on a hand-built episode, with and without the entropy term
//   KnownTail      which steps of terminated and truncated episodes qualify
//   ValueRow       the row from hand-built episodes and critics, by every rule
//   Probe          the learner's copy: same critics, leaves the learner alone,
//                  deterministic per generator
//   TrainerValues  values.csv rows at every evaluation, and a training run
//                  that is bit-identical with and without the diagnostics
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "opac/training/trainer.hpp"
#include "opac/training/value_diagnostics.hpp"
#include "opac/sim/task_registry.hpp"
#include "opac/util/random.hpp"
#include "core_test_support.hpp"

namespace opac {
namespace {

namespace fs = std::filesystem;

ValueEpisode episode(const std::vector<double>& rewards, const std::vector<double>& log_probs, bool terminated) {
  ValueEpisode e;
  e.rewards = rewards;
  e.log_probs = log_probs;
  e.terminated = terminated;
  for (size_t t = 0; t < rewards.size(); ++t) {
    e.obs.push_back({static_cast<double>(t), 0.0});
    e.actions.push_back({0.5});
  }
  return e;
}

// ---------------------------------------------------------------------------
TEST(SoftReturns, HandBuiltEpisodeWithEntropyTerm) {
  // gamma 0.5, alpha 0.1:
  //   G_2 = 3
  //   G_1 = 2 + 0.5 (3 - 0.1 * 2)      = 3.4
  //   G_0 = 1 + 0.5 (3.4 - 0.1 * (-1)) = 2.75
  // log pi of step 0 never enters: the critic's target leaves it out.
  const ValueEpisode e = episode({1, 2, 3}, {0.5, -1, 2}, true);
  const std::vector<double> g = soft_returns(e, 0.5, 0.1);
  ASSERT_EQ(g.size(), 3u);
  EXPECT_DOUBLE_EQ(g[2], 3.0);
  EXPECT_DOUBLE_EQ(g[1], 3.4);
  EXPECT_DOUBLE_EQ(g[0], 2.75);
}

TEST(SoftReturns, WithoutEntropyItIsTheDiscountedReturn) {
  const ValueEpisode e = episode({1, 1, 1, 1}, {7, 7, 7, 7}, false);
  const std::vector<double> g = soft_returns(e, 0.9, 0.0);
  EXPECT_DOUBLE_EQ(g[0], 1 + 0.9 + 0.81 + 0.729);
  EXPECT_DOUBLE_EQ(g[3], 1.0);
}

TEST(SoftReturns, RefusesMissingLogProbabilities) {
  ValueEpisode e = episode({1, 2}, {0, 0}, true);
  e.log_probs.pop_back();
  EXPECT_THROW(soft_returns(e, 0.9, 0.1), std::invalid_argument);
}

// ---------------------------------------------------------------------------
TEST(KnownTail, TerminatedEpisodeQualifiesWhole) {
  const auto steps = known_tail_steps(episode({1, 1, 1, 1, 1}, {0, 0, 0, 0, 0}, true), 300);
  EXPECT_EQ(steps, (std::vector<size_t>{0, 1, 2, 3, 4}));
}

TEST(KnownTail, TruncatedEpisodeQualifiesHorizonBeforeTheCut) {
  const ValueEpisode e = episode(std::vector<double>(10, 1.0), std::vector<double>(10, 0.0), false);
  // t <= 10 - 4: the tail of step 6 is steps 6..9, four steps.
  EXPECT_EQ(known_tail_steps(e, 4), (std::vector<size_t>{0, 1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(known_tail_steps(e, 10), (std::vector<size_t>{0}));
  EXPECT_TRUE(known_tail_steps(e, 11).empty());
  EXPECT_THROW(known_tail_steps(e, -1), std::invalid_argument);
}

// ---------------------------------------------------------------------------
// Critics Q_i(s, a) = s_0 + a_0 + offset_i.
CriticValues offset_critics(std::vector<float> offsets) {
  return [offsets](const MatrixT<float>& obs, const MatrixT<float>& act, MatrixT<float>& q) {
    q.resize(static_cast<Eigen::Index>(offsets.size()), obs.cols());
    for (Eigen::Index b = 0; b < obs.cols(); ++b)
      for (size_t i = 0; i < offsets.size(); ++i) q(i, b) = obs(0, b) + act(0, b) + offsets[i];
  };
}

TEST(ValueRow, HandBuiltEpisodesAndCriticsGiveTheKnownRow) {
  // Episode A terminates after 3 steps: every state qualifies.
  // Episode B is truncated after 4 steps; horizon 3 leaves steps 0 and 1.
  const double gamma = 0.5, alpha = 0.1;
  const ValueEpisode a = episode({1, 2, 3}, {0.5, -1, 2}, true);
  const ValueEpisode b = episode({4, 0, 0, 8}, {1, 1, 1, 1}, false);
  // Returns: A: 2.75, 3.4, 3 (SoftReturns above).
  //   B: G_3 = 8, G_2 = 0 + 0.5 (8 - 0.1) = 3.95,
  //      G_1 = 0 + 0.5 (3.95 - 0.1) = 1.925, G_0 = 4 + 0.5 (1.925 - 0.1) = 4.9125
  const double returns[] = {2.75, 3.4, 3.0, 4.9125, 1.925};
  // States s_0 = t of each sampled step, a_0 = 0.5: Q_i = t + 0.5 + offset_i.
  const double base[] = {0.5, 1.5, 2.5, 0.5, 1.5};
  double ret = 0, base_mean = 0;
  for (int k = 0; k < 5; ++k) {
    ret += returns[k] / 5;
    base_mean += base[k] / 5;
  }
  const auto critics = offset_critics({0, 1, 5});
  const std::vector<ValueEpisode> episodes{a, b};
  struct Case {
    TargetRule rule;
    double offset;  // the rule applied to {0, 1, 5}
  };
  for (const Case c : {Case{TargetRule::kMin, 0.0}, Case{TargetRule::kMeanOfSmallerTwo, 0.5},
                       Case{TargetRule::kMedian, 1.0}}) {
    SCOPED_TRACE(to_string(c.rule));
    const ValueRow row = value_row(1234, episodes, critics, c.rule, gamma, alpha, 3, true);
    EXPECT_EQ(row.step, 1234);
    EXPECT_EQ(row.states, 5);
    EXPECT_NEAR(row.ret, ret, 1e-12);
    EXPECT_NEAR(row.estimate, base_mean + c.offset, 1e-6);
    EXPECT_NEAR(row.bias, row.estimate - row.ret, 1e-12);
    // Population std of {0, 1, 5} at every state.
    EXPECT_NEAR(row.critic_std, std::sqrt(14.0 / 3.0), 1e-6);
    EXPECT_EQ(row.alpha, alpha);
    // -mean log pi over all 7 steps rolled out: -(1.5 + 4) / 7.
    EXPECT_NEAR(row.entropy, -5.5 / 7.0, 1e-12);
  }
}

TEST(ValueRow, DeterministicPolicyHasNoEntropyAndNoStatesGiveNaN) {
  const ValueEpisode short_cut = episode({1, 1}, {0, 0}, false);
  const ValueRow none = value_row(5, {short_cut}, offset_critics({0, 0}), TargetRule::kMin, 0.99, 0.0, 300, false);
  EXPECT_EQ(none.states, 0);
  EXPECT_TRUE(std::isnan(none.estimate));
  EXPECT_TRUE(std::isnan(none.ret));
  EXPECT_TRUE(std::isnan(none.bias));
  EXPECT_TRUE(std::isnan(none.entropy));
  const ValueRow some = value_row(5, {short_cut}, offset_critics({0, 2}), TargetRule::kMin, 0.99, 0.0, 1, false);
  EXPECT_EQ(some.states, 2);
  EXPECT_TRUE(std::isnan(some.entropy));
  EXPECT_NEAR(some.critic_std, 1.0, 1e-6);
}

// ---------------------------------------------------------------------------
LearnerConfig small_learner(const MujocoTask& env, const std::string& preset) {
  LearnerConfig c = LearnerConfig::preset_config(preset, env.info().obs_dim, env.info().act_dim);
  c.hidden = {16, 16};
  c.batch_size = 16;
  return c;
}

TEST(Probe, UsesTheLearnersCriticsAndLeavesTheLearnerAlone) {
  for (const std::string preset : {"opac_mean", "td3"}) {
    SCOPED_TRACE(preset);
    auto env = make_task("inverted_pendulum", "", 100);
    Learner learner(small_learner(*env, preset));
    const std::vector<uint8_t> before = learner.save_state();
    ValueProbe probe(learner);

    // The critics: the learner's own values.
    Random draw(3);
    MatrixT<float> obs(env->info().obs_dim, 7), act(env->info().act_dim, 7);
    for (Eigen::Index i = 0; i < obs.size(); ++i) obs.data()[i] = static_cast<float>(draw.normal());
    for (Eigen::Index i = 0; i < act.size(); ++i) act.data()[i] = static_cast<float>(draw.uniform(-1, 1));
    MatrixT<float> ours, theirs;
    probe.critic_values(obs, act, ours);
    CriticWorkspace<float> workspace = learner.critics().make_workspace();
    learner.critics().evaluate_for_policy(workspace, learner.critics().size(), obs, act, theirs);
    EXPECT_EQ(ours, theirs);

    // Rollouts: the same generator gives the same row; the learner is untouched.
    const std::vector<uint64_t> seeds{11, 12};
    Random r1(9), r2(9), r3(10);
    const ValueRow x = probe.measure(100, *env, seeds, r1, 20);
    const ValueRow y = probe.measure(100, *env, seeds, r2, 20);
    EXPECT_EQ(x.estimate, y.estimate);
    EXPECT_EQ(x.ret, y.ret);
    EXPECT_GT(x.states, 0);
    EXPECT_TRUE(std::isfinite(x.bias));
    EXPECT_EQ(learner.save_state(), before);
    if (preset == "td3") {
      // mu: no noise, so the generator does not matter and there is no entropy.
      const ValueRow z = probe.measure(100, *env, seeds, r3, 20);
      EXPECT_EQ(z.ret, x.ret);
      EXPECT_TRUE(std::isnan(x.entropy));
      EXPECT_EQ(x.alpha, 0.0);
    } else {
      EXPECT_TRUE(std::isfinite(x.entropy));
      EXPECT_FLOAT_EQ(static_cast<float>(x.alpha), learner.alpha());
    }
  }
}

// ---------------------------------------------------------------------------
using opac_test::TempDir;

TrainerConfig short_run(int value_episodes, const std::string& dir) {
  TrainerConfig c;
  c.total_steps = 400;
  c.random_steps = 100;
  c.eval_interval = 100;
  c.eval_episodes = 2;
  c.value_episodes = value_episodes;
  c.value_horizon = 50;
  c.replay_capacity = 1000;
  c.seed = 5;
  c.output_dir = dir;
  c.progress_interval_s = 1e9;
  return c;
}

TEST(TrainerValues, ValuesCsvAtEveryEvaluationAndTrainingUnchanged) {
  TempDir dir;
  auto train_a = make_task("inverted_pendulum", "", 100), eval_a = make_task("inverted_pendulum", "", 100);
  auto train_b = make_task("inverted_pendulum", "", 100), eval_b = make_task("inverted_pendulum", "", 100);
  const LearnerConfig learner = small_learner(*train_a, "sac");
  Trainer with(short_run(3, dir.path() + "/with"), learner, *train_a, *eval_a);
  Trainer without(short_run(0, dir.path() + "/without"), learner, *train_b, *eval_b);
  with.train(0);
  without.train(0);

  // The diagnostics draw nothing from the training run.
  EXPECT_EQ(with.learner().save_state(), without.learner().save_state());
  EXPECT_EQ(with.progress().last_episode_return, without.progress().last_episode_return);

  const std::vector<ValueRow> rows = with.value_rows();
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_TRUE(without.value_rows().empty());
  EXPECT_FALSE(fs::exists(dir.path() + "/without/values.csv"));
  const TrainerProgress p = with.progress();
  ASSERT_TRUE(p.has_value);
  EXPECT_EQ(p.last_value.step, 400);
  EXPECT_EQ(p.last_value.bias, rows.back().bias);

  std::ifstream in(dir.path() + "/with/values.csv");
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  EXPECT_EQ(line, "step,estimate,return,bias,critic_std,alpha,entropy");
  for (size_t i = 0; i < rows.size(); ++i) {
    ASSERT_TRUE(std::getline(in, line)) << "row " << i;
    std::stringstream s(line);
    std::vector<double> cols;
    for (std::string item; std::getline(s, item, ',');) cols.push_back(std::stod(item));
    ASSERT_EQ(cols.size(), 7u) << line;
    EXPECT_EQ(cols[0], 100.0 * static_cast<double>(i + 1));
    EXPECT_NEAR(cols[1], rows[i].estimate, 1e-6 * std::max(1.0, std::abs(rows[i].estimate)));
    EXPECT_NEAR(cols[2], rows[i].ret, 1e-6 * std::max(1.0, std::abs(rows[i].ret)));
    EXPECT_NEAR(cols[3], cols[1] - cols[2], 1e-6 * std::max(1.0, std::abs(cols[1])));
    EXPECT_GE(cols[4], 0.0);
    EXPECT_GT(cols[5], 0.0);  // sac's temperature
    EXPECT_TRUE(std::isfinite(cols[6]));
  }
  EXPECT_FALSE(std::getline(in, line)) << "extra row: " << line;
}

TEST(TrainerValues, ConfigFieldsValidateAndParse) {
  TrainerConfig c;
  EXPECT_EQ(c.value_episodes, 5);
  EXPECT_EQ(c.value_horizon, 300);
  c.set("value_episodes", "0");
  EXPECT_EQ(c.value_episodes, 0);
  c.set("value_horizon", "17");
  EXPECT_EQ(c.value_horizon, 17);
  EXPECT_THROW(c.set("value_episodes", "-1"), std::invalid_argument);
  EXPECT_THROW(c.set("value_horizon", "0"), std::invalid_argument);
  EXPECT_EQ(c.value_episodes, 0);
  EXPECT_EQ(c.value_horizon, 17);
  c.value_horizon = 0;
  EXPECT_THROW(c.validate(), std::invalid_argument);
  EXPECT_NE(TrainerConfig().to_yaml().find("value_episodes: 5\n"), std::string::npos);
}

}  // namespace
}  // namespace opac
