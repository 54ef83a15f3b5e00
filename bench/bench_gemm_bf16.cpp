// Benchmark (not a test): the bf16 products (bf16::gemm, libxsmm's kernels)
// at the shapes of a SALE update at TD7's sizes (256-wide layers, batches
// of 256), against this core's own bf16 peak: independent chains of the
// AVX512-BF16 dot product (vdpbf16ps, 32 multiply-adds each) with nothing
// else in the loop. A product near the peak leaves nothing to gain in it;
// what an update spends beyond its multiply-adds at the peak (bench
// learner's gflops) is then its other passes.
//
// usage: opac_bench_gemm [--seconds S]   (S: per shape, default 0.5)
// prints, one line each:
//   bench gemm peak_gmacs=<the dot-product chains' multiply-adds per second, 1e9>
//   bench gemm pass=<forward|weight_gradient|input_gradient> m=<> n=<> k=<> gmacs=<> of_peak=<gmacs / peak>
// Each figure is the best of many timed calls (the machine's other load
// lengthens some calls, not the best). Without bf16 support it prints
//   bench gemm skipped: <why>
#include <immintrin.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "opac/nn/gemm_bf16.hpp"

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

// Multiply-adds per second of 16 independent vdpbf16ps chains: 16 x 32 per
// round. Distinct starting values, so that no two chains are the same
// computation (a compiler would merge them).
__attribute__((target("avx512f,avx512bf16"))) double peak_round(long rounds) {
  __m512 a[16];
  for (int j = 0; j < 16; ++j) a[j] = _mm512_set1_ps(static_cast<float>(j));
  const __m512bh x = (__m512bh)_mm512_set1_epi32(0x3f803f80);  // pairs of 1.0
  const __m512bh y = (__m512bh)_mm512_set1_epi32(0x00010001);  // pairs of the smallest subnormal
  const auto start = Clock::now();
  for (long i = 0; i < rounds; ++i) {
#pragma GCC unroll 16
    for (int j = 0; j < 16; ++j) a[j] = _mm512_dpbf16_ps(a[j], x, y);
  }
  const double elapsed = seconds_since(start);
  float sum = 0;
  alignas(64) float lanes[16];
  for (int j = 0; j < 16; ++j) {
    _mm512_store_ps(lanes, a[j]);
    for (float v : lanes) sum += v;
  }
  if (sum == 0.5f) std::fprintf(stderr, " ");  // keeps the chains' results alive
  return static_cast<double>(rounds) * 16.0 * 32.0 / elapsed;
}

double peak_macs(double seconds) {
  double best = 0;
  const auto start = Clock::now();
  do {
    best = std::max(best, peak_round(2000000));
  } while (seconds_since(start) < seconds);
  return best;
}

struct Shape {
  const char* pass;
  int m, n, k;
};

// Best multiply-adds per second of C (m x n) = A (m x k) B (k x n) over
// calls for `seconds`, with the operands packed as the layers pack them.
double product_macs(const Shape& s, double seconds) {
  using opac::bf16::Bits;
  const int kp = opac::bf16::padded(s.k);
  std::vector<float> a_src(static_cast<size_t>(s.m) * s.k), b_src(static_cast<size_t>(s.k) * s.n);
  for (size_t i = 0; i < a_src.size(); ++i) a_src[i] = static_cast<float>((i * 7919) % 1000) / 1000.0f - 0.5f;
  for (size_t i = 0; i < b_src.size(); ++i) b_src[i] = static_cast<float>((i * 104729) % 1000) / 1000.0f - 0.5f;
  std::vector<Bits> a(static_cast<size_t>(s.m) * kp), b(static_cast<size_t>(kp) * s.n);
  opac::bf16::pack_a(a_src.data(), s.m, /*transpose=*/false, s.m, s.k, a.data());
  opac::bf16::pack_b(b_src.data(), s.k, /*transpose=*/false, s.k, s.n, b.data());
  std::vector<float> c(static_cast<size_t>(s.m) * s.n);
  double best = 1e30;
  const auto start = Clock::now();
  do {
    const auto t = Clock::now();
    opac::bf16::gemm(s.m, s.n, kp, a.data(), s.m, b.data(), 0.0f, c.data(), s.m);
    best = std::min(best, seconds_since(t));
  } while (seconds_since(start) < seconds);
  return static_cast<double>(s.m) * s.n * s.k / best;
}

}  // namespace

int main(int argc, char** argv) {
  double seconds = 0.5;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--seconds") == 0 && i + 1 < argc) {
      seconds = std::atof(argv[++i]);
      if (!(seconds > 0)) {
        std::fprintf(stderr, "--seconds takes a positive number, not '%s'\n", argv[i]);
        return 2;
      }
    } else {
      std::fprintf(stderr, "usage: %s [--seconds S]\n", argv[0]);
      return 2;
    }
  }
  if (!opac::bf16::support().ok) {  // nothing to measure on this CPU; the other benchmarks go on
    std::printf("bench gemm skipped: %s\n", opac::bf16::support().reason.c_str());
    return 0;
  }
  const double peak = peak_macs(seconds);
  std::printf("bench gemm peak_gmacs=%.1f\n", peak / 1e9);
  // TD7's sizes: 256 units, batches of 256; a critic body's input is
  // [h; zsa; zs] (768 rows), the actor's and g's about 512 and 256.
  const Shape shapes[] = {{"forward", 256, 256, 256},         {"forward", 256, 256, 512},
                          {"forward", 256, 256, 768},         {"weight_gradient", 256, 256, 256},
                          {"weight_gradient", 256, 768, 256}, {"input_gradient", 256, 256, 256},
                          {"input_gradient", 512, 256, 256}};
  for (const Shape& s : shapes) {
    const double macs = product_macs(s, seconds);
    std::printf("bench gemm pass=%s m=%d n=%d k=%d gmacs=%.1f of_peak=%.2f\n", s.pass, s.m, s.n, s.k, macs / 1e9,
                macs / peak);
  }
  return 0;
}
