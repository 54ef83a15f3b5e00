// The learner cut over several threads computes the same update as on one
// (up to the summation order of the gradients) and stays deterministic.
#include <gtest/gtest.h>

#include <vector>

#include "opac/learner/learner.hpp"
#include "opac/util/fork_join.hpp"

namespace opac {
namespace {

void fill(ReplayBuffer& buffer, int n, uint64_t seed) {
  Random rng(seed);
  std::vector<float> s(buffer.obs_dim()), a(buffer.act_dim()), s2(buffer.obs_dim());
  for (int i = 0; i < n; ++i) {
    for (auto& x : s) x = static_cast<float>(rng.normal());
    for (auto& x : a) x = static_cast<float>(rng.uniform(-1, 1));
    for (auto& x : s2) x = static_cast<float>(rng.normal());
    buffer.add(s.data(), a.data(), static_cast<float>(rng.normal()), s2.data(), rng.uniform() < 0.1, false);
  }
}

LearnerConfig small_config(const std::string& preset, int threads) {
  LearnerConfig c = LearnerConfig::preset_config(preset, 5, 3);
  c.hidden = {32, 32};
  c.batch_size = 33;  // not a multiple of the thread count
  c.threads = threads;
  c.seed = 11;
  return c;
}

float max_abs_difference(const Learner& a, const Learner& b) {
  float worst = 0;
  const auto na = a.networks();
  const auto nb = b.networks();
  for (size_t k = 0; k < na.size(); ++k) {
    worst = std::max(worst, (na[k]->parameters() - nb[k]->parameters()).cwiseAbs().maxCoeff());
  }
  return worst;
}

class LearnerThreads : public ::testing::TestWithParam<std::string> {};

TEST_P(LearnerThreads, TwoThreadsMatchOneUpToRounding) {
  Learner one(small_config(GetParam(), 1));
  Learner two(small_config(GetParam(), 2));
  ASSERT_EQ(max_abs_difference(one, two), 0.0f);  // same initialisation
  ReplayBuffer b1(5, 3, 1000, 4), b2(5, 3, 1000, 4);
  fill(b1, 500, 9);
  fill(b2, 500, 9);
  Batch<float> x1, x2;
  for (int i = 0; i < 10; ++i) {
    b1.sample(33, x1);
    b2.sample(33, x2);
    const auto s1 = one.update(x1);
    const auto s2 = two.update(x2);
    EXPECT_NEAR(s1.critic_loss, s2.critic_loss, 1e-4f * (1 + std::abs(s1.critic_loss)));
  }
  const float diff = max_abs_difference(one, two);
  EXPECT_LT(diff, 1e-5f);
  EXPECT_NEAR(one.log_alpha(), two.log_alpha(), 1e-6f);
}

TEST_P(LearnerThreads, TwoThreadRunsAreBitIdentical) {
  Learner a(small_config(GetParam(), 2));
  Learner b(small_config(GetParam(), 2));
  ReplayBuffer ba(5, 3, 1000, 4), bb(5, 3, 1000, 4);
  fill(ba, 500, 9);
  fill(bb, 500, 9);
  Batch<float> xa, xb;
  for (int i = 0; i < 20; ++i) {
    ba.sample(33, xa);
    bb.sample(33, xb);
    a.update(xa);
    b.update(xb);
  }
  EXPECT_EQ(max_abs_difference(a, b), 0.0f);
}

INSTANTIATE_TEST_SUITE_P(Presets, LearnerThreads, ::testing::Values("opac_mean", "opac_median", "sac", "td3"));

TEST(ForkJoin, RunsEveryMemberAndRethrows) {
  ForkJoin team(3);
  EXPECT_EQ(team.size(), 3);
  std::vector<int> hits(3, 0);
  auto mark = [&](int i) { hits[i] += i + 1; };
  for (int k = 0; k < 100; ++k) team.run(mark);
  EXPECT_EQ(hits, (std::vector<int>{100, 200, 300}));
  auto fail = [](int i) {
    if (i == 2) throw std::runtime_error("member 2 failed");
  };
  EXPECT_THROW(team.run(fail), std::runtime_error);
  team.run(mark);  // still usable after a failure
  EXPECT_EQ(hits[2], 303);
  EXPECT_THROW(ForkJoin(0), std::invalid_argument);
}

}  // namespace
}  // namespace opac
