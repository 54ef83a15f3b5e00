// Built with AVX-512F and -ffp-contract=off (cmake/opac_core.cmake): no
// multiply-add is fused, so every operation rounds as the Eigen code's does.
#include <immintrin.h>

#include "opac/nn/update_kernels.hpp"

namespace opac {
namespace avx512 {

float sum_and_square_norm(float* out, const float* const* parts, int count, int64_t n) {
  __m512 norm = _mm512_setzero_ps();
  int64_t j = 0;
  for (; j + 16 <= n; j += 16) {
    __m512 s = _mm512_loadu_ps(parts[0] + j);
    for (int k = 1; k < count; ++k) s = _mm512_add_ps(s, _mm512_loadu_ps(parts[k] + j));
    _mm512_storeu_ps(out + j, s);
    norm = _mm512_add_ps(norm, _mm512_mul_ps(s, s));
  }
  float tail = 0.0f;
  for (; j < n; ++j) {
    float s = parts[0][j];
    for (int k = 1; k < count; ++k) s += parts[k][j];
    out[j] = s;
    tail += s * s;
  }
  return _mm512_reduce_add_ps(norm) + tail;
}

void adam(float* p, float* m, float* v, const float* g, int64_t n, float b1, float b2, float step_size,
          float inv_sqrt_bias2, float eps) {
  const float c1 = 1.0f - b1, c2 = 1.0f - b2;
  const __m512 vb1 = _mm512_set1_ps(b1), vb2 = _mm512_set1_ps(b2), vc1 = _mm512_set1_ps(c1),
               vc2 = _mm512_set1_ps(c2), vstep = _mm512_set1_ps(step_size), vib2 = _mm512_set1_ps(inv_sqrt_bias2),
               veps = _mm512_set1_ps(eps);
  int64_t j = 0;
  for (; j + 16 <= n; j += 16) {
    const __m512 gj = _mm512_loadu_ps(g + j);
    const __m512 mj = _mm512_add_ps(_mm512_mul_ps(vb1, _mm512_loadu_ps(m + j)), _mm512_mul_ps(vc1, gj));
    const __m512 vj =
        _mm512_add_ps(_mm512_mul_ps(vb2, _mm512_loadu_ps(v + j)), _mm512_mul_ps(vc2, _mm512_mul_ps(gj, gj)));
    const __m512 denom = _mm512_add_ps(_mm512_mul_ps(_mm512_sqrt_ps(vj), vib2), veps);
    const __m512 delta = _mm512_div_ps(_mm512_mul_ps(vstep, mj), denom);
    _mm512_storeu_ps(m + j, mj);
    _mm512_storeu_ps(v + j, vj);
    _mm512_storeu_ps(p + j, _mm512_sub_ps(_mm512_loadu_ps(p + j), delta));
  }
  for (; j < n; ++j) {
    const float mj = b1 * m[j] + c1 * g[j];
    const float vj = b2 * v[j] + c2 * (g[j] * g[j]);
    m[j] = mj;
    v[j] = vj;
    p[j] -= step_size * mj / (__builtin_sqrtf(vj) * inv_sqrt_bias2 + eps);
  }
}

}  // namespace avx512
}  // namespace opac
