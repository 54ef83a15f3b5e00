// The fused update passes of the bf16 learner (update_kernels.hpp) and
// Adam's step in parts: the same numbers as the Eigen code they replace,
// bit for bit, for lengths that are and are not whole 16-float blocks, and
// for any cut of the parameters into parts.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "opac/nn/adam.hpp"
#include "opac/nn/update_kernels.hpp"
#include "opac/util/random.hpp"

namespace opac {
namespace {

VectorT<float> random_vector(Random& rng, Eigen::Index n, float scale) {
  VectorT<float> v(n);
  for (Eigen::Index i = 0; i < n; ++i) v(i) = scale * static_cast<float>(rng.normal());
  return v;
}

bool same_bits(const VectorT<float>& a, const VectorT<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), sizeof(float) * a.size()) == 0;
}

TEST(UpdateKernels, SumOfPartsIsEigensSumAndItsSquaredNormIsTheNorm) {
  if (!avx512::available()) GTEST_SKIP() << "no AVX-512F on this CPU";
  Random rng(3);
  for (const Eigen::Index n : {1, 15, 16, 17, 250, 72193}) {
    for (const int count : {1, 2, 3}) {
      std::vector<VectorT<float>> parts;
      std::vector<const float*> pointers;
      for (int k = 0; k < count; ++k) parts.push_back(random_vector(rng, n, 0.3f));
      for (const auto& p : parts) pointers.push_back(p.data());
      VectorT<float> expected = parts[0];
      for (int k = 1; k < count; ++k) expected += parts[k];
      VectorT<float> out(n);
      const float norm = avx512::sum_and_square_norm(out.data(), pointers.data(), count, n);
      EXPECT_TRUE(same_bits(out, expected)) << "n " << n << ", " << count << " parts";
      // The norm is summed in another order: equal to float rounding.
      const double exact = expected.cast<double>().squaredNorm();
      EXPECT_NEAR(norm, exact, 1e-5 * exact + 1e-30) << "n " << n;
    }
  }
}

TEST(UpdateKernels, NormIsNotFiniteWhenAGradientIsNot) {
  if (!avx512::available()) GTEST_SKIP() << "no AVX-512F on this CPU";
  for (const Eigen::Index at : {0, 20, 33}) {  // in a block, and in the tail
    VectorT<float> a = VectorT<float>::Constant(34, 0.5f), b = a, out(34);
    b(at) = std::numeric_limits<float>::quiet_NaN();
    const float* parts[2] = {a.data(), b.data()};
    EXPECT_FALSE(std::isfinite(avx512::sum_and_square_norm(out.data(), parts, 2, 34))) << "NaN at " << at;
    b(at) = std::numeric_limits<float>::infinity();
    EXPECT_FALSE(std::isfinite(avx512::sum_and_square_norm(out.data(), parts, 2, 34))) << "Inf at " << at;
  }
}

// Several steps by begin_step() and step_range() over 1, 2 or 3 parts, in
// any order: the same bits for every cut; against Adam::step, the same
// moments bit for bit and parameters within two units in their last place
// (step() takes Eigen's approximate square root, step_range() the exact one).
TEST(UpdateKernels, AdamInPartsIsAdamsStep) {
  Random rng(11);
  const AdamConfig config{3e-4, 0.9, 0.999, 1e-8};
  for (const Eigen::Index n : {1, 16, 31, 4099}) {
    VectorT<float> p0 = random_vector(rng, n, 1.0f);
    std::vector<VectorT<float>> grads;
    for (int t = 0; t < 5; ++t) grads.push_back(random_vector(rng, n, t == 3 ? 1e-6f : 0.5f));

    Adam<float> whole(n, config);
    VectorT<float> p_whole = p0;
    for (const auto& g : grads) whole.step(p_whole, g);

    VectorT<float> first_cut;
    for (const int members : {1, 2, 3}) {
      Adam<float> parts(n, config);
      VectorT<float> p_parts = p0;
      for (const auto& g : grads) {
        parts.begin_step();
        for (int m = members - 1; m >= 0; --m) {
          parts.step_range(n * m / members, n * (m + 1) / members, p_parts.data(), g.data());
        }
      }
      if (members == 1) first_cut = p_parts;
      EXPECT_TRUE(same_bits(p_parts, first_cut)) << "n " << n << ": " << members << " parts differ from 1";
      EXPECT_EQ(parts.steps(), whole.steps());
      EXPECT_TRUE(same_bits(parts.first_moment(), whole.first_moment())) << "n " << n;
      EXPECT_TRUE(same_bits(parts.second_moment(), whole.second_moment())) << "n " << n;
      for (Eigen::Index i = 0; i < n; ++i) {
        const float ulp = std::nextafter(std::fabs(p_whole(i)), INFINITY) - std::fabs(p_whole(i));
        ASSERT_NEAR(p_parts(i), p_whole(i), 2 * ulp) << "n " << n << ", parameter " << i;
      }
      // And it moved: the steps were taken.
      EXPECT_FALSE(same_bits(p_parts, p0));
    }
  }
}

TEST(UpdateKernels, AdamRefusesARangeOutsideItsParameters) {
  Adam<float> adam(8, AdamConfig{1e-3, 0.9, 0.999, 1e-8});
  VectorT<float> p = VectorT<float>::Zero(8), g = VectorT<float>::Ones(8);
  adam.begin_step();
  EXPECT_THROW(adam.step_range(0, 9, p.data(), g.data()), std::invalid_argument);
  EXPECT_THROW(adam.step_range(5, 4, p.data(), g.data()), std::invalid_argument);
  EXPECT_TRUE(p.isZero());
}

}  // namespace
}  // namespace opac
