// SALE's elementwise passes on AVX-512 for float: ELU forward and backward
// and AvgL1Norm. At TD7's sizes they are most of an update's
// time when written element by element (libm's expm1f alone was 39% of a
// bf16 update), so layers.hpp and avg_l1_norm.cpp call these when
// avx512::available() (update_kernels.hpp) and keep the plain loops for
// double and for other CPUs.
//
// expm1 here is our own: x = k ln2 + r with |r| <= ln2 / 2, e^r - 1 by its
// Taylor polynomial to r^8 (relative error below 1e-7 over the range, no
// cancellation near 0), then expm1(x) = 2^k (e^r - 1) + (2^k - 1). It is
// within 2 ulp of libm's on x <= 0, the only side ELU takes it on
// (test_activation_kernels), not bit-identical to it.
#pragma once

#include <cstdint>

namespace opac {
namespace avx512 {

// In place, y[i] = y[i] > 0 ? y[i] : expm1(y[i]) for i in [0, n).
void elu_forward(float* y, int64_t n);
// In place, g[i] = y[i] > 0 ? g[i] : g[i] (y[i] + 1) for the ELU output y.
void elu_backward(const float* y, float* g, int64_t n);

// One sample (column) of AvgL1Norm (avg_l1_norm.hpp), n features:
// forward: returns m = mean |x_i| and writes y = x / max(m, eps);
float avg_l1_norm_forward(const float* x, float* y, int64_t n, float eps);
// backward for m >= eps: dx = (dy - (dy . y / n) sign(y)) / m.
void avg_l1_norm_backward(const float* y, const float* dy, float* dx, int64_t n, float m);

}  // namespace avx512
}  // namespace opac
