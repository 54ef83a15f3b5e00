// The layer kinds of the networks (dense, and the ReLU and ELU activations),
// as forward/backward function pairs on column-major batches (features x
// batch).
#pragma once

#include <cmath>
#include <type_traits>

#include "opac/nn/activation_kernels.hpp"
#include "opac/nn/gemm.hpp"
#include "opac/nn/update_kernels.hpp"
#include "opac/nn/tensor.hpp"

namespace opac {

// y = W x + b (b broadcast over the batch columns).
template <typename T, typename W, typename B, typename X, typename Y>
void dense_forward(const W& weight, const B& bias, const X& x, Y& y) {
  gemm(weight, Op::kNone, x, Op::kNone, typename Y::Scalar(0), y);
  y.colwise() += bias;
}

// Given dy = dL/dy: dW += dy x^T, db += sum over the batch of dy (with
// accumulate false: dW = ..., db = ...), and, when dx is not null,
// dx = W^T dy. y (forward) and *dx must already have their shapes (gemm()
// checks them).
template <typename T, typename W, typename GW, typename GB, typename X, typename DY>
void dense_backward(const W& weight, GW& grad_weight, GB& grad_bias, const X& x, const DY& dy,
                    MatrixT<T>* dx, bool accumulate = true) {
  gemm(dy, Op::kNone, x, Op::kTranspose, accumulate ? T(1) : T(0), grad_weight);
  if (accumulate) {
    grad_bias.noalias() += dy.rowwise().sum();
  } else {
    grad_bias.noalias() = dy.rowwise().sum();
  }
  if (dx != nullptr) gemm(weight, Op::kTranspose, dy, Op::kNone, T(0), *dx);
}

// In place: y = max(y, 0).
template <typename Y>
void relu_forward(Y& y) {
  y = y.cwiseMax(typename Y::Scalar(0));
}

// dL/dz = dL/dy where the ReLU output y is positive, else 0 (in place on g).
// A plain loop: the compiler vectorises it, Eigen's select() here it does not.
template <typename Y, typename G>
void relu_backward(const Y& y, G& g) {
  using T = typename Y::Scalar;
  const T* yp = y.data();
  T* gp = g.data();
  const Eigen::Index n = y.size();
  for (Eigen::Index i = 0; i < n; ++i) gp[i] = yp[i] > T(0) ? gp[i] : T(0);
}

// In place: y = y where y > 0, exp(y) - 1 otherwise (ELU with alpha = 1;
// expm1 keeps the small negative values exact).
template <typename Y>
void elu_forward(Y& y) {
  using T = typename Y::Scalar;
  T* yp = y.data();
  const Eigen::Index n = y.size();
  if constexpr (std::is_same<T, float>::value) {
    if (avx512::available()) return avx512::elu_forward(yp, n);
  }
  for (Eigen::Index i = 0; i < n; ++i) yp[i] = yp[i] > T(0) ? yp[i] : std::expm1(yp[i]);
}

// dL/dz = dL/dy where the ELU output y is positive, else dL/dy (y + 1):
// ELU'(z) = exp(z) = y + 1 for z <= 0, so the output alone is enough (in
// place on g). Both sides give 1 at z = 0.
template <typename Y, typename G>
void elu_backward(const Y& y, G& g) {
  using T = typename Y::Scalar;
  const T* yp = y.data();
  T* gp = g.data();
  const Eigen::Index n = y.size();
  if constexpr (std::is_same<T, float>::value) {
    if (avx512::available()) return avx512::elu_backward(yp, gp, n);
  }
  for (Eigen::Index i = 0; i < n; ++i) gp[i] = yp[i] > T(0) ? gp[i] : gp[i] * (yp[i] + T(1));
}

}  // namespace opac
