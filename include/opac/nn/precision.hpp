// The precision of the networks' matrix products.
//   fp32: float inputs, float accumulation (OpenBLAS's sgemm).
//   bf16: bfloat16 inputs (float rounded to nearest even, 8-bit mantissa),
//         float accumulation (AVX512-BF16 dot products through libxsmm).
// Everything else (master weights, gradients, Adam moments, biases, the
// element-wise passes, the losses) stays float in both.
#pragma once

#include <string>

namespace opac {

enum class Precision { kFp32, kBf16 };

std::string to_string(Precision precision);

}  // namespace opac
