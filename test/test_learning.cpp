// A learning test: every preset must solve a one-step continuous bandit with
// a known optimum.
//
// Observation s ~ U[-1, 1]^2 (irrelevant to the reward), action a in [-1, 1]^2,
// reward r = -sum_k (a_k - a*_k)^2 with a* = (0.5, -0.3), and every transition
// terminal, so Q(s, a) = r exactly and the best deterministic action is a*
// for every s. The learner starts from a buffer of uniform-random
// transitions, then alternates collecting with its exploration policy and
// updating. At the end tanh(mean) (TD3: mu) must be within 0.1 of a* in each
// coordinate at several observations.
#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <cstdio>
#include <string>
#include <tuple>
#include <vector>

#include "opac/nn/gemm_bf16.hpp"
#include "opac/learner/learner.hpp"

namespace opac {
namespace {

constexpr int kObs = 2;
constexpr int kAct = 2;
constexpr float kOptimum[kAct] = {0.5f, -0.3f};
constexpr float kTolerance = 0.1f;

// Budget (tune this, not the tolerance). With 6,000 updates every preset
// already passes for seed 2024, but OPAC (worst error 0.061, its temperature
// still falling at Adam's top speed from alpha = 1) and TD3 (0.086) with
// little margin; at 15,000 the worst errors over seeds 1-5 were OPAC
// 0.018-0.043, SAC 0.012-0.032, TD3 0.049-0.069.
constexpr int kRandomTransitions = 3000;
constexpr int kUpdates = 15000;

float bandit_reward(const float* a) {
  float r = 0;
  for (int k = 0; k < kAct; ++k) r -= (a[k] - kOptimum[k]) * (a[k] - kOptimum[k]);
  return r;
}

struct Result {
  float worst_error = 0;  // max over observations and coordinates of |a_k - a*_k|
  std::vector<std::vector<float>> actions;
};

Result evaluate(Learner& learner, const std::vector<std::vector<float>>& observations) {
  Result res;
  for (const auto& obs : observations) {
    float a[kAct];
    learner.act(obs.data(), a, true);
    res.actions.emplace_back(a, a + kAct);
    for (int k = 0; k < kAct; ++k) res.worst_error = std::max(res.worst_error, std::abs(a[k] - kOptimum[k]));
  }
  return res;
}

// Every preset in each precision (bf16: the products with bf16 inputs and
// float accumulation; skipped, saying why, on a CPU without AVX512-BF16).
class BanditLearning : public ::testing::TestWithParam<std::tuple<std::string, Precision>> {};

TEST_P(BanditLearning, DeterministicActionReachesTheOptimum) {
  const std::string preset = std::get<0>(GetParam());
  const Precision precision = std::get<1>(GetParam());
  if (precision == Precision::kBf16 && !bf16::support().ok) GTEST_SKIP() << bf16::support().reason;
  LearnerConfig config = LearnerConfig::preset_config(preset, kObs, kAct);
  config.precision = precision;
  config.hidden = {64, 64};
  config.sale_hidden = 64;  // SALE's networks (td7, opac_sale) as small
  config.sale_zs_dim = 64;
  config.batch_size = 64;
  config.seed = 2024;
  Learner learner(config);
  ReplayBuffer buffer(kObs, kAct, 100000, 7);
  Random env(31);

  float obs[kObs], next_obs[kObs], action[kAct];
  auto draw_obs = [&](float* o) {
    for (int k = 0; k < kObs; ++k) o[k] = static_cast<float>(env.uniform(-1, 1));
  };
  auto step = [&](const float* a) {
    // One-step episode: s' is the next episode's first observation; it never
    // enters the target because the transition is terminal.
    draw_obs(next_obs);
    buffer.add(obs, a, bandit_reward(a), next_obs, /*terminal=*/true, /*truncated=*/false);
    std::copy(next_obs, next_obs + kObs, obs);
  };

  draw_obs(obs);
  for (int i = 0; i < kRandomTransitions; ++i) {
    for (int k = 0; k < kAct; ++k) action[k] = static_cast<float>(env.uniform(-1, 1));
    step(action);
  }

  std::vector<std::vector<float>> probes;
  for (float x : {-0.9f, 0.0f, 0.9f})
    for (float y : {-0.9f, 0.0f, 0.9f}) probes.push_back({x, y});

  const Result before = evaluate(learner, probes);
  Batch<float> batch;
  UpdateStats<float> stats;
  for (int u = 0; u < kUpdates; ++u) {
    learner.act(obs, action, false);
    for (int k = 0; k < kAct; ++k) {
      ASSERT_TRUE(std::isfinite(action[k]));
      ASSERT_GE(action[k], -1.0f);
      ASSERT_LE(action[k], 1.0f);
    }
    step(action);
    buffer.sample(config.batch_size, batch);
    stats = learner.update(batch);
    ASSERT_TRUE(std::isfinite(stats.critic_loss)) << "update " << u;
    ASSERT_TRUE(std::isfinite(stats.actor_loss)) << "update " << u;
    // Every transition is terminal: the target is the reward itself.
    if (u % 500 == 0) {
      EXPECT_NEAR(stats.mean_target, batch.reward.mean(), 1e-5f) << "update " << u;
    }
  }
  const Result after = evaluate(learner, probes);

  std::printf("[%s %s] worst |a - a*| before %.3f, after %.3f (alpha %.4g, critic loss %.3g, %lld updates)\n",
              preset.c_str(), to_string(precision).c_str(), before.worst_error, after.worst_error, learner.alpha(), stats.critic_loss,
              static_cast<long long>(learner.num_updates()));
  for (size_t i = 0; i < probes.size(); ++i) {
    SCOPED_TRACE("s = (" + std::to_string(probes[i][0]) + ", " + std::to_string(probes[i][1]) + ")");
    for (int k = 0; k < kAct; ++k) {
      EXPECT_NEAR(after.actions[i][k], kOptimum[k], kTolerance) << "coordinate " << k;
    }
  }
  // It learned something (the initial policy is not already there).
  EXPECT_GT(before.worst_error, kTolerance);
}

INSTANTIATE_TEST_SUITE_P(Presets, BanditLearning,
                         ::testing::Combine(::testing::ValuesIn(LearnerConfig::preset_names()),
                                            ::testing::Values(Precision::kFp32, Precision::kBf16)),
                         [](const ::testing::TestParamInfo<std::tuple<std::string, Precision>>& info) {
                           return std::get<0>(info.param) + "_" + to_string(std::get<1>(info.param));
                         });

}  // namespace
}  // namespace opac

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
