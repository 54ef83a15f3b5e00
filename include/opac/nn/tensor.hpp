// Matrix types of the learning core. Batches are column-major with one
// sample per column (features x batch), so each dense layer is one GEMM.
// Eigen is built with EIGEN_USE_BLAS (see CMakeLists.txt), so the products
// below run in OpenBLAS.
#pragma once

#include <Eigen/Core>

namespace opac {

template <typename T>
using MatrixT = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor>;
template <typename T>
using VectorT = Eigen::Matrix<T, Eigen::Dynamic, 1>;
template <typename T>
using RowVectorT = Eigen::Matrix<T, 1, Eigen::Dynamic>;

using Matrix = MatrixT<float>;
using Vector = VectorT<float>;

// Resizes only when the shape differs, so steady-state calls never allocate.
template <typename Derived>
void ensure_shape(Eigen::PlainObjectBase<Derived>& m, Eigen::Index rows, Eigen::Index cols) {
  if (m.rows() != rows || m.cols() != cols) m.resize(rows, cols);
}

}  // namespace opac
