// Adam against steps computed by hand with PyTorch's formula:
//   m_t = b1 m_{t-1} + (1 - b1) g_t
//   v_t = b2 v_{t-1} + (1 - b2) g_t^2
//   p_t = p_{t-1} - lr / (1 - b1^t) * m_t / (sqrt(v_t) / sqrt(1 - b2^t) + eps)
// The expected numbers below were computed in a separate python3 session with
// exactly these three lines, in double precision, for
//   p_0 = (0.5, -1.5),  g_1 = (0.2, -0.4),  g_2 = (-0.1, 0.3),  g_3 = (0.05, 0.0).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include "opac/io/byte_stream.hpp"
#include "opac/nn/adam.hpp"

namespace opac {
namespace {

const double kP0[2] = {0.5, -1.5};
const double kGrad[3][2] = {{0.2, -0.4}, {-0.1, 0.3}, {0.05, 0.0}};

struct HandStep {
  double p[2];
  double m[2];
  double v[2];
};

// lr 0.1, b1 0.9, b2 0.999, eps 1e-8.
// t = 1: m = 0.1 g1 = (0.02, -0.04), v = 0.001 g1^2 = (4e-5, 1.6e-4),
//        m / (1 - 0.9) = g1, sqrt(v) / sqrt(1 - 0.999) = |g1|, so
//        p = p0 - 0.1 * g1 / (|g1| + 1e-8) = (0.5 - 0.1 * 0.2 / 0.20000001, ...)
const AdamConfig kConfigA{0.1, 0.9, 0.999, 1e-8};
const HandStep kStepsA[3] = {
    {{0.40000000499999977, -1.4000000025},
     {0.019999999999999997, -0.039999999999999994},
     {4.0000000000000044e-05, 0.00016000000000000018}},
    {{0.37336630271867577, -1.3910675020121357},
     {0.008, -0.006000000000000005},
     {4.996000000000006e-05, 0.00024984000000000025}},
    {{0.3393233904720769, -1.3841626532898004},
     {0.012199999999999999, -0.005400000000000005},
     {5.241004000000006e-05, 0.00024959016000000023}},
};

// lr 0.05, b1 0.5, b2 0.75, eps 0.1: a large epsilon, so where eps enters
// matters. (Adding eps to the uncorrected sqrt(v), as in the paper's
// "efficient" form lr sqrt(1 - b2^t) / (1 - b1^t) * m / (sqrt(v) + eps),
// would end at p_3 = (0.46928729066254390, -1.4770052656973083) instead.)
// t = 1: m = (0.1, -0.2), v = (0.01, 0.04), m_hat = g1, sqrt(v_hat) = |g1|,
//        p = (0.5 - 0.05 * 0.2 / 0.3, -1.5 + 0.05 * 0.4 / 0.5) = (0.4666..., -1.46)
// t = 2: m_0 = 0.5 * 0.1 + 0.5 * (-0.1) = 0, so p_0 does not move.
const AdamConfig kConfigB{0.05, 0.5, 0.75, 0.1};
const HandStep kStepsB[3] = {
    {{0.4666666666666667, -1.46}, {0.1, -0.2}, {0.010000000000000002, 0.04000000000000001}},
    {{0.4666666666666667, -1.4674669745913265}, {0.0, 0.04999999999999999}, {0.010000000000000002, 0.052500000000000005}},
    {{0.46013007200102607, -1.4714245069259835}, {0.025, 0.024999999999999994}, {0.008125000000000002, 0.03937500000000001}},
};

template <typename T>
VectorT<T> vec2(double a, double b) {
  VectorT<T> v(2);
  v << static_cast<T>(a), static_cast<T>(b);
  return v;
}

void expect_rel(double actual, double expected, double rel, double abs_floor, const char* what, int t, int i) {
  EXPECT_NEAR(actual, expected, rel * std::abs(expected) + abs_floor) << what << " at step " << t << ", element " << i;
}

// Runs the three steps and compares p, m, v and the step counter with the
// hand-computed values, to relative tolerance `rel` (p) and `rel_moments`.
template <typename T>
void check_three_steps(const AdamConfig& config, const HandStep (&expected)[3], double rel, double rel_moments) {
  Adam<T> adam(2, config);
  EXPECT_EQ(adam.steps(), 0);
  VectorT<T> p = vec2<T>(kP0[0], kP0[1]);
  for (int t = 0; t < 3; ++t) {
    adam.step(p, vec2<T>(kGrad[t][0], kGrad[t][1]));
    EXPECT_EQ(adam.steps(), t + 1);
    for (int i = 0; i < 2; ++i) {
      expect_rel(p(i), expected[t].p[i], rel, 0.0, "parameter", t + 1, i);
      expect_rel(adam.first_moment()(i), expected[t].m[i], rel_moments, 1e-300, "first moment", t + 1, i);
      expect_rel(adam.second_moment()(i), expected[t].v[i], rel_moments, 1e-300, "second moment", t + 1, i);
    }
  }
}

}  // namespace

TEST(Adam, DoubleMatchesHandComputedSteps) {
  check_three_steps<double>(kConfigA, kStepsA, 1e-13, 1e-12);
}

TEST(Adam, DoubleMatchesHandComputedStepsWithLargeEpsilon) {
  check_three_steps<double>(kConfigB, kStepsB, 1e-13, 1e-12);
}

// In float the betas themselves round (1 - 0.999f is 0.000999987), so the
// second moment is off by about 1.3e-5 relative; the parameters, which move by
// 0.01 to 0.1 per step, must still agree to a few 1e-6.
TEST(Adam, FloatMatchesHandComputedSteps) {
  check_three_steps<float>(kConfigA, kStepsA, 5e-6, 3e-5);
}

TEST(Adam, FloatMatchesHandComputedStepsWithLargeEpsilon) {
  check_three_steps<float>(kConfigB, kStepsB, 5e-6, 3e-5);
}

// The first step moves every parameter by about lr against the sign of its
// gradient whatever the gradient's scale (m_hat / sqrt(v_hat) = sign(g)).
TEST(Adam, FirstStepIsLearningRateTimesSign) {
  AdamConfig config;
  config.learning_rate = 1e-3;
  Adam<double> adam(4, config);
  VectorT<double> p = VectorT<double>::Zero(4);
  VectorT<double> g(4);
  g << 1e-3, -5.0, 200.0, -0.25;
  adam.step(p, g);
  for (int i = 0; i < 4; ++i) {
    const double sign = g(i) > 0 ? 1.0 : -1.0;
    // p = -lr g / (|g| + eps): off from -lr sign(g) by lr eps / |g|.
    EXPECT_NEAR(p(i), -1e-3 * sign, 1e-3 * 2e-8 / std::abs(g(i)) + 1e-15) << i;
  }
}

TEST(Adam, StepRejectsWrongSizesAndDoesNotCount) {
  Adam<double> adam(2, AdamConfig{});
  VectorT<double> p = VectorT<double>::Zero(3);
  VectorT<double> g = VectorT<double>::Zero(3);
  EXPECT_THROW(adam.step(p, g), std::invalid_argument);
  VectorT<double> p2 = VectorT<double>::Zero(2);
  EXPECT_THROW(adam.step(p2, g), std::invalid_argument);
  EXPECT_EQ(adam.steps(), 0);
  EXPECT_EQ(adam.first_moment().squaredNorm(), 0.0);
}

// ---------------------------------------------------------------------------
// Save / load
// ---------------------------------------------------------------------------

template <typename T>
void check_round_trip() {
  Adam<T> original(2, kConfigA);
  VectorT<T> p = vec2<T>(kP0[0], kP0[1]);
  for (int t = 0; t < 2; ++t) original.step(p, vec2<T>(kGrad[t][0], kGrad[t][1]));

  ByteWriter out;
  original.save(out);
  Adam<T> restored(2, kConfigA);
  ByteReader in(out.bytes());
  restored.load(in, "test");
  EXPECT_EQ(in.remaining(), 0u);
  EXPECT_EQ(restored.steps(), 2);
  EXPECT_EQ(restored.first_moment(), original.first_moment());
  EXPECT_EQ(restored.second_moment(), original.second_moment());

  // The restored optimiser continues exactly as the original does: the bias
  // correction depends on the restored step count.
  VectorT<T> p_original = p, p_restored = p;
  original.step(p_original, vec2<T>(kGrad[2][0], kGrad[2][1]));
  restored.step(p_restored, vec2<T>(kGrad[2][0], kGrad[2][1]));
  EXPECT_EQ(p_restored, p_original);
  EXPECT_EQ(restored.steps(), 3);
  const double rel = sizeof(T) == sizeof(double) ? 1e-13 : 5e-6;
  for (int i = 0; i < 2; ++i) expect_rel(p_restored(i), kStepsA[2].p[i], rel, 0.0, "parameter", 3, i);
}

TEST(Adam, SaveLoadRoundTripDouble) { check_round_trip<double>(); }
TEST(Adam, SaveLoadRoundTripFloat) { check_round_trip<float>(); }

TEST(Adam, LoadRefusesOtherSizeOrTruncatedDataAndChangesNothing) {
  Adam<double> source(2, kConfigA);
  VectorT<double> p = vec2<double>(kP0[0], kP0[1]);
  source.step(p, vec2<double>(kGrad[0][0], kGrad[0][1]));
  ByteWriter out;
  source.save(out);

  Adam<double> other_size(3, kConfigA);
  ByteReader in(out.bytes());
  EXPECT_THROW(other_size.load(in, "test"), std::runtime_error);
  EXPECT_EQ(other_size.steps(), 0);
  EXPECT_EQ(other_size.first_moment().size(), 3);
  EXPECT_EQ(other_size.first_moment().squaredNorm(), 0.0);

  // Truncated bytes: no partial state is taken.
  Adam<double> target(2, kConfigA);
  VectorT<double> q = vec2<double>(1.0, 2.0);
  target.step(q, vec2<double>(0.7, -0.7));
  target.step(q, vec2<double>(0.7, -0.7));
  const VectorT<double> m_before = target.first_moment();
  const VectorT<double> v_before = target.second_moment();
  std::vector<uint8_t> bytes = out.bytes();
  bytes.resize(bytes.size() - 4);
  ByteReader truncated(bytes);
  EXPECT_THROW(target.load(truncated, "test"), std::runtime_error);
  EXPECT_EQ(target.steps(), 2);
  EXPECT_EQ(target.first_moment(), m_before);
  EXPECT_EQ(target.second_moment(), v_before);

  // A negative step count is refused.
  ByteWriter bad;
  bad.put<int64_t>(-1);
  const VectorT<double> zeros = VectorT<double>::Zero(2);
  bad.put_array(zeros.data(), 2);
  bad.put_array(zeros.data(), 2);
  ByteReader bad_in(bad.bytes());
  EXPECT_THROW(target.load(bad_in, "test"), std::runtime_error);
  EXPECT_EQ(target.steps(), 2);
}

// Moments that no Adam step can produce (NaN, infinite, a negative second
// moment) are refused naming the moment, and nothing changes.
TEST(Adam, LoadRefusesNonFiniteOrNegativeMomentsAndChangesNothing) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  struct Case {
    double m0, v0;
    const char* expected;
  };
  const Case cases[] = {
      {nan, 0.5, "critic 2 optimiser first moment holds NaN at index 0"},
      {0.1, inf, "critic 2 optimiser second moment holds +inf at index 0"},
      {-inf, 0.5, "critic 2 optimiser first moment holds -inf"},
      {0.1, -0.5, "critic 2 optimiser second moment holds a negative value"},
  };
  Adam<double> target(2, kConfigA);
  VectorT<double> q = vec2<double>(1.0, 2.0);
  target.step(q, vec2<double>(0.7, -0.7));
  const VectorT<double> m_before = target.first_moment();
  const VectorT<double> v_before = target.second_moment();
  for (const Case& c : cases) {
    SCOPED_TRACE(c.expected);
    ByteWriter bad;
    bad.put<int64_t>(3);
    const VectorT<double> m = vec2<double>(c.m0, 0.25), v = vec2<double>(c.v0, 0.5);
    bad.put_array(m.data(), 2);
    bad.put_array(v.data(), 2);
    ByteReader in(bad.bytes());
    try {
      target.load(in, "critic 2");
      ADD_FAILURE() << "accepted";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(c.expected), std::string::npos) << e.what();
    }
    EXPECT_EQ(target.steps(), 1);
    EXPECT_EQ(target.first_moment(), m_before);
    EXPECT_EQ(target.second_moment(), v_before);
  }
}

// ---------------------------------------------------------------------------
// Constructor validation
// ---------------------------------------------------------------------------

template <typename T>
void check_constructor_validation() {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const auto make = [](double lr, double b1, double b2, double eps) { return Adam<T>(2, AdamConfig{lr, b1, b2, eps}); };

  EXPECT_NO_THROW(make(3e-4, 0.9, 0.999, 1e-8));
  EXPECT_NO_THROW(make(3e-4, 0.0, 0.0, 1e-8));  // betas may be 0
  EXPECT_NO_THROW(make(1e-12, 0.999999, 0.999999, 1e-30));

  for (double lr : {0.0, -1e-3, -0.0, nan}) {
    EXPECT_THROW(make(lr, 0.9, 0.999, 1e-8), std::invalid_argument) << "learning_rate " << lr;
  }
  for (double b : {1.0, 1.5, -0.1, -1e-12, nan}) {
    EXPECT_THROW(make(3e-4, b, 0.999, 1e-8), std::invalid_argument) << "beta1 " << b;
    EXPECT_THROW(make(3e-4, 0.9, b, 1e-8), std::invalid_argument) << "beta2 " << b;
  }
  for (double eps : {0.0, -1e-8, nan}) {
    EXPECT_THROW(make(3e-4, 0.9, 0.999, eps), std::invalid_argument) << "epsilon " << eps;
  }
}

TEST(Adam, ConstructorRefusesBadHyperparametersDouble) { check_constructor_validation<double>(); }
TEST(Adam, ConstructorRefusesBadHyperparametersFloat) { check_constructor_validation<float>(); }

}  // namespace opac

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
