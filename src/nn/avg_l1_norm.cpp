#include "opac/nn/avg_l1_norm.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "opac/nn/activation_kernels.hpp"
#include "opac/nn/update_kernels.hpp"

namespace opac {
namespace {

std::string shape(Eigen::Index rows, Eigen::Index cols) {
  return std::to_string(rows) + " x " + std::to_string(cols);
}

}  // namespace

template <typename T>
void avg_l1_norm_forward(const Eigen::Ref<const MatrixT<T>>& x, Eigen::Ref<MatrixT<T>> y, RowVectorT<T>& mean_abs) {
  if (x.rows() == 0) throw std::invalid_argument("avg_l1_norm_forward: the input has no features");
  if (y.rows() != x.rows() || y.cols() != x.cols()) {
    throw std::invalid_argument("avg_l1_norm_forward: output is " + shape(y.rows(), y.cols()) + ", input is " +
                                shape(x.rows(), x.cols()));
  }
  const T eps = static_cast<T>(kAvgL1NormEpsilon);
  mean_abs.resize(x.cols());
  if constexpr (std::is_same<T, float>::value) {
    if (avx512::available()) {
      for (Eigen::Index b = 0; b < x.cols(); ++b) {
        mean_abs(b) = avx512::avg_l1_norm_forward(x.col(b).data(), y.col(b).data(), x.rows(), eps);
      }
      return;
    }
  }
  for (Eigen::Index b = 0; b < x.cols(); ++b) {
    mean_abs(b) = x.col(b).cwiseAbs().sum() / static_cast<T>(x.rows());
    y.col(b) = x.col(b) / std::max(mean_abs(b), eps);
  }
}

template <typename T>
void avg_l1_norm_backward(const Eigen::Ref<const MatrixT<T>>& y, const RowVectorT<T>& mean_abs,
                          const Eigen::Ref<const MatrixT<T>>& d_y, Eigen::Ref<MatrixT<T>> d_x) {
  if (mean_abs.cols() != y.cols() || d_y.rows() != y.rows() || d_y.cols() != y.cols() || d_x.rows() != y.rows() ||
      d_x.cols() != y.cols()) {
    throw std::invalid_argument("avg_l1_norm_backward: output " + shape(y.rows(), y.cols()) + ", " +
                                std::to_string(mean_abs.cols()) + " means, output gradient " +
                                shape(d_y.rows(), d_y.cols()) + ", input gradient " + shape(d_x.rows(), d_x.cols()) +
                                " do not fit");
  }
  const T eps = static_cast<T>(kAvgL1NormEpsilon);
  const T n = static_cast<T>(y.rows());
  for (Eigen::Index b = 0; b < y.cols(); ++b) {
    const T m = mean_abs(b);
    if (m < eps) {
      d_x.col(b) = d_y.col(b) / eps;  // the clamp: m is a constant there
      continue;
    }
    // The mean's part: dm/dx_j = sign(x_j) / n, and sign(x_j) = sign(y_j).
    if constexpr (std::is_same<T, float>::value) {
      if (avx512::available()) {
        avx512::avg_l1_norm_backward(y.col(b).data(), d_y.col(b).data(), d_x.col(b).data(), y.rows(), m);
        continue;
      }
    }
    const T through_mean = d_y.col(b).dot(y.col(b)) / n;
    d_x.col(b) = (d_y.col(b) - through_mean * y.col(b).cwiseSign()) / m;
  }
}

template void avg_l1_norm_forward<float>(const Eigen::Ref<const MatrixT<float>>&, Eigen::Ref<MatrixT<float>>,
                                         RowVectorT<float>&);
template void avg_l1_norm_forward<double>(const Eigen::Ref<const MatrixT<double>>&, Eigen::Ref<MatrixT<double>>,
                                          RowVectorT<double>&);
template void avg_l1_norm_backward<float>(const Eigen::Ref<const MatrixT<float>>&, const RowVectorT<float>&,
                                          const Eigen::Ref<const MatrixT<float>>&, Eigen::Ref<MatrixT<float>>);
template void avg_l1_norm_backward<double>(const Eigen::Ref<const MatrixT<double>>&, const RowVectorT<double>&,
                                           const Eigen::Ref<const MatrixT<double>>&, Eigen::Ref<MatrixT<double>>);

}  // namespace opac
