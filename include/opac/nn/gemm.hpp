// C = alpha op(A) op(B) + beta C through OpenBLAS's cblas_?gemm, on Eigen
// column-major matrices or maps. Called directly rather than through Eigen's
// product expressions, which clear C before every product.
#pragma once

#include <cblas.h>

#include <stdexcept>

#include "opac/nn/tensor.hpp"

namespace opac {

enum class Op { kNone, kTranspose };

namespace detail {
inline void gemm_raw(CBLAS_TRANSPOSE ta, CBLAS_TRANSPOSE tb, int m, int n, int k, float alpha, const float* a, int lda,
                     const float* b, int ldb, float beta, float* c, int ldc) {
  cblas_sgemm(CblasColMajor, ta, tb, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc);
}
inline void gemm_raw(CBLAS_TRANSPOSE ta, CBLAS_TRANSPOSE tb, int m, int n, int k, double alpha, const double* a,
                     int lda, const double* b, int ldb, double beta, double* c, int ldc) {
  cblas_dgemm(CblasColMajor, ta, tb, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc);
}
}  // namespace detail

// c = op_a(a) * op_b(b) + beta * c; c must already have the product's shape.
template <typename A, typename B, typename C>
void gemm(const A& a, Op op_a, const B& b, Op op_b, typename C::Scalar beta, C& c) {
  using T = typename C::Scalar;
  const Eigen::Index m = op_a == Op::kNone ? a.rows() : a.cols();
  const Eigen::Index k = op_a == Op::kNone ? a.cols() : a.rows();
  const Eigen::Index kb = op_b == Op::kNone ? b.rows() : b.cols();
  const Eigen::Index n = op_b == Op::kNone ? b.cols() : b.rows();
  if (k != kb || c.rows() != m || c.cols() != n) throw std::invalid_argument("gemm: shapes do not agree");
  if (m == 0 || n == 0) return;
  detail::gemm_raw(op_a == Op::kNone ? CblasNoTrans : CblasTrans, op_b == Op::kNone ? CblasNoTrans : CblasTrans,
                   static_cast<int>(m), static_cast<int>(n), static_cast<int>(k), T(1), a.data(),
                   static_cast<int>(std::max<Eigen::Index>(1, a.outerStride())), b.data(),
                   static_cast<int>(std::max<Eigen::Index>(1, b.outerStride())), beta, c.data(),
                   static_cast<int>(std::max<Eigen::Index>(1, c.outerStride())));
}

}  // namespace opac
