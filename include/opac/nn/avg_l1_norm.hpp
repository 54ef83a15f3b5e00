// SALE's AvgL1Norm (Fujimoto et al. 2023, "For SALE"), per sample (column)
// of a features x batch matrix:
//   AvgL1Norm(x) = x / max(m, eps),   m = (1/n) sum_i |x_i|,   eps = 1e-8,
// n the number of features. It keeps the scale of an embedding fixed (mean
// absolute value 1) whatever the network feeding it does.
//
// Backward, for y = x / m (m >= eps), with dL/dy = g:
//   dL/dx_j = (g_j - (1/n) sign(x_j) sum_i g_i y_i) / m,
// and dL/dx = g / eps where the clamp holds (m < eps), as PyTorch's
// x / x.abs().mean(-1, keepdim=True).clamp(min=eps) differentiates
// (sign(0) = 0; at m = eps the gradient passes through m).
#pragma once

#include "opac/nn/tensor.hpp"

namespace opac {

constexpr double kAvgL1NormEpsilon = 1e-8;

// y = AvgL1Norm(x) (y has x's shape and may be a block of a larger matrix,
// such as the rows of a network's input; it must not overlap x), and
// mean_abs(b) = m of column b, which the backward pass needs besides y.
// Throws std::invalid_argument for differing shapes or no features.
template <typename T>
void avg_l1_norm_forward(const Eigen::Ref<const MatrixT<T>>& x, Eigen::Ref<MatrixT<T>> y, RowVectorT<T>& mean_abs);

// d_x = dL/dx given d_y = dL/dy, for the forward pass whose output was y and
// whose column means were mean_abs. d_x must not overlap d_y. Throws
// std::invalid_argument for shapes that do not fit each other.
template <typename T>
void avg_l1_norm_backward(const Eigen::Ref<const MatrixT<T>>& y, const RowVectorT<T>& mean_abs,
                          const Eigen::Ref<const MatrixT<T>>& d_y, Eigen::Ref<MatrixT<T>> d_x);

}  // namespace opac
