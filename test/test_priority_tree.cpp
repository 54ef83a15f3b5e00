// The sum tree behind LAP's replay (opac/learner/priority_tree.hpp): sums,
// the slot at a point of the running sum, sampling frequencies against the
// priorities (chi-square), a rebuild from saved priorities bit for bit, and
// bad input refused without a change.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include "opac/learner/priority_tree.hpp"
#include "opac/util/random.hpp"

namespace {

using opac::PriorityTree;

TEST(PriorityTree, SumsAndTheSlotAtEachPoint) {
  PriorityTree t(5);  // 8 leaves, 3 unused
  const std::vector<double> p = {1.0, 0.0, 2.5, 0.5, 3.0};
  for (size_t i = 0; i < p.size(); ++i) t.set(i, p[i]);
  EXPECT_EQ(t.total(), 7.0);
  EXPECT_EQ(t.max(), 3.0);
  // Slot i covers [sum before i, + p_i): 0:[0,1) 2:[1,3.5) 3:[3.5,4) 4:[4,7).
  EXPECT_EQ(t.find(0.0), 0u);
  EXPECT_EQ(t.find(0.999), 0u);
  EXPECT_EQ(t.find(1.0), 2u);  // slot 1 has no priority: never found
  EXPECT_EQ(t.find(3.49), 2u);
  EXPECT_EQ(t.find(3.5), 3u);
  EXPECT_EQ(t.find(4.0), 4u);
  EXPECT_EQ(t.find(6.999), 4u);
  EXPECT_EQ(t.find(7.0), 4u);   // at the end by rounding: the last slot with a priority
  EXPECT_EQ(t.find(1e9), 4u);
  t.set(4, 0.0);
  EXPECT_EQ(t.find(6.5), 3u);
  EXPECT_EQ(t.total(), 4.0);
}

TEST(PriorityTree, SamplingFrequenciesMatchThePriorities) {
  // 20 slots of priorities 1 .. 20 (one 0), 200,000 draws: Pearson's
  // chi-square over the 19 slots with a priority, 18 degrees of freedom;
  // 42.3 is its 0.999 quantile.
  const size_t n = 20;
  PriorityTree t(n);
  for (size_t i = 0; i < n; ++i) t.set(i, i == 7 ? 0.0 : std::pow(1.0 + i, 0.4));
  opac::Random rng(11);
  const int draws = 200000;
  std::vector<int> counts(n, 0);
  for (int k = 0; k < draws; ++k) ++counts[t.find(rng.uniform() * t.total())];
  EXPECT_EQ(counts[7], 0);
  double chi2 = 0;
  for (size_t i = 0; i < n; ++i) {
    if (i == 7) continue;
    const double expected = draws * t.priority(i) / t.total();
    chi2 += (counts[i] - expected) * (counts[i] - expected) / expected;
  }
  EXPECT_LT(chi2, 42.3);
}

TEST(PriorityTree, ARebuildFromItsPrioritiesIsTheSameTree) {
  PriorityTree a(1000);
  opac::Random rng(3);
  for (int k = 0; k < 5000; ++k) a.set(rng.uniform_index(1000), rng.uniform() * 10);
  PriorityTree b(1000);
  b.set_all(a.all());
  EXPECT_EQ(a.total(), b.total());  // bit for bit: every node is its children's sum
  for (int k = 0; k < 1000; ++k) {
    const double u = rng.uniform() * a.total();
    EXPECT_EQ(a.find(u), b.find(u));
  }
}

TEST(PriorityTree, BadInputIsRefusedAndChangesNothing) {
  EXPECT_THROW(PriorityTree(0), std::invalid_argument);
  PriorityTree t(3);
  EXPECT_THROW(t.find(0.0), std::logic_error);  // nothing to sample
  t.set(1, 2.0);
  for (double bad : {-1.0, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    EXPECT_THROW(t.set(0, bad), std::invalid_argument);
  }
  EXPECT_THROW(t.set(3, 1.0), std::invalid_argument);
  EXPECT_THROW(t.set_all({1.0, 2.0}), std::invalid_argument);
  EXPECT_THROW(t.set_all({1.0, -2.0, 0.0}), std::invalid_argument);
  EXPECT_EQ(t.all(), (std::vector<double>{0.0, 2.0, 0.0}));
  EXPECT_EQ(t.total(), 2.0);
}

}  // namespace
