// SALE's elementwise passes on AVX-512 (activation_kernels.hpp) against
// their definitions in double: ELU (its expm1 within 2 float ulp of the
// exact value over x <= 0, the positive side untouched), ELU's backward
// pass, and AvgL1Norm forward and backward, on lengths that end inside a
// 16-float block.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "opac/nn/activation_kernels.hpp"
#include "opac/nn/update_kernels.hpp"
#include "opac/util/random.hpp"

namespace opac {
namespace {

// |a - b| in units of float's spacing at b.
double ulps(float a, double b) {
  const double spacing = std::nextafter(static_cast<float>(std::abs(b)), INFINITY) - static_cast<float>(std::abs(b));
  return std::abs(a - b) / (spacing > 0 ? spacing : 1e-45);
}

TEST(ActivationKernels, EluIsWithinTwoUlpOfExpm1AndKeepsThePositiveSide) {
  if (!avx512::available()) GTEST_SKIP() << "this CPU has no AVX-512F";
  std::vector<float> x;
  // A sweep of the negative side, from -100 to -1e-8, and both signs near 0.
  for (double v = -100; v < -1e-8; v *= 0.999) x.push_back(static_cast<float>(v));
  for (double v = -1e-8; v < -1e-30; v *= 0.9) x.push_back(static_cast<float>(v));
  Random rng(1);
  for (int i = 0; i < 1000; ++i) x.push_back(static_cast<float>(3 * rng.normal()));
  x.push_back(0.0f);
  x.push_back(-0.0f);
  x.resize(x.size() / 16 * 16 + 7);  // a tail of 7
  std::vector<float> y = x;
  avx512::elu_forward(y.data(), static_cast<int64_t>(y.size()));
  double worst = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    if (x[i] > 0) {
      ASSERT_EQ(y[i], x[i]) << i;
      continue;
    }
    const double exact = std::expm1(static_cast<double>(x[i]));
    worst = std::max(worst, ulps(y[i], exact));
    ASSERT_LE(ulps(y[i], exact), 2.0) << "x = " << x[i] << ": " << y[i] << " vs " << exact;
  }
  RecordProperty("worst_ulps", std::to_string(worst));
}

TEST(ActivationKernels, EluBackwardScalesTheNegativeSideByItsDerivative) {
  if (!avx512::available()) GTEST_SKIP() << "this CPU has no AVX-512F";
  Random rng(2);
  for (int n : {1, 15, 16, 17, 100}) {
    std::vector<float> y(n), g(n);
    for (int i = 0; i < n; ++i) {
      const float x = static_cast<float>(rng.normal());
      y[i] = x > 0 ? x : static_cast<float>(std::expm1(static_cast<double>(x)));
      g[i] = static_cast<float>(rng.normal());
    }
    std::vector<float> out = g;
    avx512::elu_backward(y.data(), out.data(), n);
    for (int i = 0; i < n; ++i) EXPECT_EQ(out[i], y[i] > 0 ? g[i] : g[i] * (y[i] + 1.0f)) << n << " " << i;
  }
}

TEST(ActivationKernels, AvgL1NormForwardAndBackwardMatchTheirDefinitions) {
  if (!avx512::available()) GTEST_SKIP() << "this CPU has no AVX-512F";
  Random rng(3);
  for (int n : {1, 7, 16, 33, 256}) {
    std::vector<float> x(n), dy(n), y(n), dx(n);
    for (int i = 0; i < n; ++i) {
      x[i] = static_cast<float>(rng.normal());
      dy[i] = static_cast<float>(rng.normal());
    }
    if (n > 1) x[0] = 0.0f;  // sign(0) = 0
    const float m = avx512::avg_l1_norm_forward(x.data(), y.data(), n, 1e-8f);
    double mean = 0;
    for (float v : x) mean += std::abs(v);
    mean /= n;
    EXPECT_NEAR(m, mean, 1e-6 * mean) << n;
    for (int i = 0; i < n; ++i) EXPECT_NEAR(y[i], x[i] / mean, 1e-6 * (1 + std::abs(x[i] / mean))) << n << " " << i;
    avx512::avg_l1_norm_backward(y.data(), dy.data(), dx.data(), n, m);
    double dot = 0;
    for (int i = 0; i < n; ++i) dot += static_cast<double>(dy[i]) * y[i];
    for (int i = 0; i < n; ++i) {
      const double sign = y[i] > 0 ? 1 : y[i] < 0 ? -1 : 0;
      const double exact = (dy[i] - dot / n * sign) / m;
      EXPECT_NEAR(dx[i], exact, 1e-5 * (1 + std::abs(exact))) << n << " " << i;
    }
  }
  // Under the clamp (all zeros) y is zero and the mean zero.
  std::vector<float> zeros(20, 0.0f), y(20, 1.0f);
  EXPECT_EQ(avx512::avg_l1_norm_forward(zeros.data(), y.data(), 20, 1e-8f), 0.0f);
  for (float v : y) EXPECT_EQ(v, 0.0f);
}

}  // namespace
}  // namespace opac
