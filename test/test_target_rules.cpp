// Target rules of the critic ensemble (combine_target_values and friends) on
// hand-computed numbers.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <stdexcept>
#include <string>
#include <vector>

#include "opac/learner/critic_ensemble.hpp"
#include "learner_probe.hpp"

namespace opac {
namespace {

// One column per triple, rows = critics.
template <typename T>
MatrixT<T> columns(const std::vector<std::vector<double>>& cols) {
  const Eigen::Index rows = static_cast<Eigen::Index>(cols.front().size());
  MatrixT<T> q(rows, static_cast<Eigen::Index>(cols.size()));
  for (size_t b = 0; b < cols.size(); ++b) {
    EXPECT_EQ(static_cast<Eigen::Index>(cols[b].size()), rows);
    for (Eigen::Index i = 0; i < rows; ++i) q(i, static_cast<Eigen::Index>(b)) = static_cast<T>(cols[b][i]);
  }
  return q;
}

struct Case {
  std::array<double, 3> q;
  double min, mean_of_smaller_two, median;
};

// Every value below is worked out by hand.
const std::vector<Case>& cases() {
  static const std::vector<Case> c = {
      {{1.0, 2.0, 3.0}, 1.0, 1.5, 2.0},
      {{3.0, 1.0, 2.0}, 1.0, 1.5, 2.0},
      {{10.0, -2.0, 4.0}, -2.0, 1.0, 4.0},
      {{1.0, 1.0, 5.0}, 1.0, 1.0, 1.0},      // tie at the bottom
      {{5.0, 1.0, 5.0}, 1.0, 3.0, 5.0},      // tie at the top
      {{2.0, 2.0, 2.0}, 2.0, 2.0, 2.0},      // all equal
      {{-3.0, -1.0, 4.0}, -3.0, -2.0, -1.0}, // negatives
      {{4.0, -3.0, -1.0}, -3.0, -2.0, -1.0},
      {{-5.0, -5.0, -1.0}, -5.0, -5.0, -5.0},
      {{-1.0, -5.0, -5.0}, -5.0, -5.0, -5.0},
      {{-0.25, 0.75, 0.5}, -0.25, 0.125, 0.5},
      {{100.0, 0.0, -100.0}, -100.0, -50.0, 0.0},
  };
  return c;
}

template <typename T>
class TargetRules : public ::testing::Test {};
using Scalars = ::testing::Types<float, double>;
TYPED_TEST_SUITE(TargetRules, Scalars);

TYPED_TEST(TargetRules, HandComputedTriplesColumnByColumn) {
  using T = TypeParam;
  std::vector<std::vector<double>> cols;
  for (const Case& c : cases()) cols.push_back({c.q[0], c.q[1], c.q[2]});
  const MatrixT<T> q = columns<T>(cols);
  RowVectorT<T> out_min, out_mean, out_median;
  combine_target_values<T>(TargetRule::kMin, q, out_min);
  combine_target_values<T>(TargetRule::kMeanOfSmallerTwo, q, out_mean);
  combine_target_values<T>(TargetRule::kMedian, q, out_median);
  ASSERT_EQ(out_min.cols(), q.cols());
  ASSERT_EQ(out_mean.cols(), q.cols());
  ASSERT_EQ(out_median.cols(), q.cols());
  for (size_t b = 0; b < cases().size(); ++b) {
    const Case& c = cases()[b];
    const auto j = static_cast<Eigen::Index>(b);
    SCOPED_TRACE("triple (" + std::to_string(c.q[0]) + ", " + std::to_string(c.q[1]) + ", " +
                 std::to_string(c.q[2]) + ")");
    // All these values are exact in binary floating point.
    EXPECT_EQ(out_min(j), static_cast<T>(c.min));
    EXPECT_EQ(out_mean(j), static_cast<T>(c.mean_of_smaller_two));
    EXPECT_EQ(out_median(j), static_cast<T>(c.median));
  }
}

TYPED_TEST(TargetRules, InexactValuesMatchHandComputedMean) {
  using T = TypeParam;
  const MatrixT<T> q = columns<T>({{0.1, 0.7, 0.2}, {-0.3, 0.9, -0.6}});
  RowVectorT<T> out;
  combine_target_values<T>(TargetRule::kMeanOfSmallerTwo, q, out);
  const T tol = std::is_same<T, float>::value ? T(1e-6) : T(1e-14);
  EXPECT_NEAR(out(0), T(0.15), tol);
  EXPECT_NEAR(out(1), T(-0.45), tol);
  combine_target_values<T>(TargetRule::kMedian, q, out);
  EXPECT_EQ(out(0), static_cast<T>(0.2));
  EXPECT_EQ(out(1), static_cast<T>(-0.3));
}

TYPED_TEST(TargetRules, AllSixOrderingsGiveTheSameAnswer) {
  using T = TypeParam;
  for (const std::array<double, 3>& base :
       {std::array<double, 3>{7.0, -2.5, 3.0}, std::array<double, 3>{1.0, 1.0, 5.0},
        std::array<double, 3>{-5.0, -5.0, -1.0}}) {
    std::array<double, 3> p = base;
    std::sort(p.begin(), p.end());
    const double expect_min = p[0], expect_mean = 0.5 * (p[0] + p[1]), expect_median = p[1];
    std::vector<std::vector<double>> cols;
    do {
      cols.push_back({p[0], p[1], p[2]});
    } while (std::next_permutation(p.begin(), p.end()));
    // Triples with a tie have fewer distinct orderings; 7, -2.5, 3 has all six.
    if (base[0] == 7.0) {
      ASSERT_EQ(cols.size(), 6u);
    }
    const MatrixT<T> q = columns<T>(cols);
    RowVectorT<T> out_min, out_mean, out_median;
    combine_target_values<T>(TargetRule::kMin, q, out_min);
    combine_target_values<T>(TargetRule::kMeanOfSmallerTwo, q, out_mean);
    combine_target_values<T>(TargetRule::kMedian, q, out_median);
    for (Eigen::Index b = 0; b < q.cols(); ++b) {
      EXPECT_EQ(out_min(b), static_cast<T>(expect_min)) << "ordering " << b;
      EXPECT_EQ(out_mean(b), static_cast<T>(expect_mean)) << "ordering " << b;
      EXPECT_EQ(out_median(b), static_cast<T>(expect_median)) << "ordering " << b;
    }
  }
}

TYPED_TEST(TargetRules, ExplicitSixOrderingsOfOneTriple) {
  using T = TypeParam;
  // (4, -1, 2.5): min -1, mean of smaller two 0.75, median 2.5.
  const MatrixT<T> q = columns<T>({{4, -1, 2.5},
                                   {4, 2.5, -1},
                                   {-1, 4, 2.5},
                                   {-1, 2.5, 4},
                                   {2.5, 4, -1},
                                   {2.5, -1, 4}});
  RowVectorT<T> out;
  combine_target_values<T>(TargetRule::kMin, q, out);
  for (Eigen::Index b = 0; b < 6; ++b) EXPECT_EQ(out(b), T(-1)) << b;
  combine_target_values<T>(TargetRule::kMeanOfSmallerTwo, q, out);
  for (Eigen::Index b = 0; b < 6; ++b) EXPECT_EQ(out(b), T(0.75)) << b;
  combine_target_values<T>(TargetRule::kMedian, q, out);
  for (Eigen::Index b = 0; b < 6; ++b) EXPECT_EQ(out(b), T(2.5)) << b;
}

TYPED_TEST(TargetRules, MinOfTwoCritics) {
  using T = TypeParam;
  const MatrixT<T> q = columns<T>({{1, 2}, {2, 1}, {-3, -3}, {-1, 4}, {0.5, -0.25}});
  RowVectorT<T> out;
  combine_target_values<T>(TargetRule::kMin, q, out);
  ASSERT_EQ(out.cols(), 5);
  EXPECT_EQ(out(0), T(1));
  EXPECT_EQ(out(1), T(1));
  EXPECT_EQ(out(2), T(-3));
  EXPECT_EQ(out(3), T(-1));
  EXPECT_EQ(out(4), T(-0.25));
}

TYPED_TEST(TargetRules, OutputIsReshapedToTheBatch) {
  using T = TypeParam;
  const MatrixT<T> q = columns<T>({{1, 2, 3}, {6, 5, 4}});
  RowVectorT<T> out = RowVectorT<T>::Constant(7, T(99));
  combine_target_values<T>(TargetRule::kMedian, q, out);
  ASSERT_EQ(out.cols(), 2);
  EXPECT_EQ(out(0), T(2));
  EXPECT_EQ(out(1), T(5));
}

TYPED_TEST(TargetRules, ThreeCriticRulesRefuseTwoCritics) {
  using T = TypeParam;
  const MatrixT<T> q = columns<T>({{1, 2}, {3, 4}});
  RowVectorT<T> out;
  EXPECT_THROW(combine_target_values<T>(TargetRule::kMeanOfSmallerTwo, q, out), std::invalid_argument);
  EXPECT_THROW(combine_target_values<T>(TargetRule::kMedian, q, out), std::invalid_argument);
  EXPECT_NO_THROW(combine_target_values<T>(TargetRule::kMin, q, out));
}

TEST(CheckTargetRule, ThreeCriticRulesNeedThreeCritics) {
  EXPECT_THROW(check_target_rule(TargetRule::kMeanOfSmallerTwo, 2), std::invalid_argument);
  EXPECT_THROW(check_target_rule(TargetRule::kMedian, 2), std::invalid_argument);
  EXPECT_THROW(check_target_rule(TargetRule::kMedian, 4), std::invalid_argument);
  EXPECT_THROW(check_target_rule(TargetRule::kMeanOfSmallerTwo, 1), std::invalid_argument);
  EXPECT_NO_THROW(check_target_rule(TargetRule::kMeanOfSmallerTwo, 3));
  EXPECT_NO_THROW(check_target_rule(TargetRule::kMedian, 3));
  EXPECT_NO_THROW(check_target_rule(TargetRule::kMin, 2));
  EXPECT_NO_THROW(check_target_rule(TargetRule::kMin, 3));
  EXPECT_THROW(check_target_rule(TargetRule::kMin, 0), std::invalid_argument);
}

TEST(CheckTargetRule, MessageNamesRuleAndCount) {
  try {
    check_target_rule(TargetRule::kMedian, 2);
    FAIL() << "median with 2 critics was accepted";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("median"), std::string::npos) << what;
    EXPECT_NE(what.find('2'), std::string::npos) << what;
  }
  try {
    check_target_rule(TargetRule::kMeanOfSmallerTwo, 2);
    FAIL() << "mean_of_smaller_two with 2 critics was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("mean_of_smaller_two"), std::string::npos) << e.what();
  }
}

// to_string's names are the ones the learner's target_rule setting reads
// (target_rule_from_string, learner_probe.hpp), and no others.
TEST(TargetRuleNames, RoundTrip) {
  for (TargetRule rule : {TargetRule::kMin, TargetRule::kMeanOfSmallerTwo, TargetRule::kMedian}) {
    EXPECT_EQ(target_rule_from_string(to_string(rule)), rule) << to_string(rule);
  }
  EXPECT_EQ(to_string(TargetRule::kMin), "min");
  EXPECT_EQ(to_string(TargetRule::kMeanOfSmallerTwo), "mean_of_smaller_two");
  EXPECT_EQ(to_string(TargetRule::kMedian), "median");
  EXPECT_EQ(target_rule_from_string("min"), TargetRule::kMin);
  EXPECT_EQ(target_rule_from_string("mean_of_smaller_two"), TargetRule::kMeanOfSmallerTwo);
  EXPECT_EQ(target_rule_from_string("median"), TargetRule::kMedian);
}

TEST(TargetRuleNames, UnknownNameThrowsNamingIt) {
  for (const std::string name : {"mean", "Min", "", "medianx", "max"}) {
    try {
      target_rule_from_string(name);
      FAIL() << "'" << name << "' was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("'" + name + "'"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace opac

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
