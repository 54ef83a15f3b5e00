// The elementwise passes of a parameter update, fused and on AVX-512: the
// sum of the team's gradient slices with its squared norm, and the Adam
// step. The bf16 learner runs them (its CPU check guarantees AVX-512); each
// is one pass over memory where the Eigen expressions make several, and
// each member of the team takes a contiguous part of the parameters.
//
// The arithmetic is that of the Eigen expressions they replace, operation
// for operation and without fused multiply-adds. The gradient sum is the
// same bit for bit. Adam's square root is the exact (IEEE) one, where
// Eigen's SSE packets use an approximate reciprocal root and a Newton step
// (EIGEN_FAST_MATH), so a parameter can differ from Adam<float>::step's in
// its last bit; the moments are the same bit for bit (test_update_kernels).
#pragma once

#include <cstdint>

namespace opac {
namespace avx512 {

// Whether this CPU runs AVX-512F (the kernels below need it).
bool available();

// out[j] = parts[0][j] + parts[1][j] + ... + parts[count - 1][j], added in
// that order, for j in [0, n); returns the sum of out[j]^2 (in float).
float sum_and_square_norm(float* out, const float* const* parts, int count, int64_t n);

// Adam's step on n parameters, as Adam<float>::step computes it:
//   m = b1 m + (1 - b1) g,  v = b2 v + (1 - b2) g^2,
//   p -= step_size m / (sqrt(v) inv_sqrt_bias2 + eps).
void adam(float* p, float* m, float* v, const float* g, int64_t n, float b1, float b2, float step_size,
          float inv_sqrt_bias2, float eps);

}  // namespace avx512
}  // namespace opac
