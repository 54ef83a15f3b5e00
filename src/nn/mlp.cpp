#include "opac/nn/mlp.hpp"

#include <cmath>
#include <stdexcept>

#include "opac/io/byte_stream.hpp"
#include "opac/nn/layers.hpp"
#include "opac/util/finite.hpp"
#include "opac/util/random.hpp"

namespace opac {

template <typename T>
Mlp<T>::Mlp(const std::vector<int>& sizes) : sizes_(sizes) {
  if (sizes_.size() < 2) throw std::invalid_argument("Mlp: sizes needs an input and an output size");
  for (size_t i = 0; i < sizes_.size(); ++i) {
    if (sizes_[i] <= 0) {
      throw std::invalid_argument("Mlp: layer size " + std::to_string(i) + " is " + std::to_string(sizes_[i]) +
                                  ", must be positive");
    }
  }
  size_t total = 0;
  for (int l = 0; l + 1 < static_cast<int>(sizes_.size()); ++l) {
    offsets_.push_back(total);
    total += static_cast<size_t>(sizes_[l]) * sizes_[l + 1] + sizes_[l + 1];
  }
  params_ = VectorT<T>::Zero(static_cast<Eigen::Index>(total));
  grads_ = VectorT<T>::Zero(static_cast<Eigen::Index>(total));
}

template <typename T>
void Mlp<T>::initialize(Random& rng) {
  for (int l = 0; l < num_layers(); ++l) {
    const double bound = 1.0 / std::sqrt(static_cast<double>(sizes_[l]));
    auto w = weight(l);
    // Row-major draw order (output unit by output unit), as a person reads W.
    for (Eigen::Index r = 0; r < w.rows(); ++r)
      for (Eigen::Index c = 0; c < w.cols(); ++c) w(r, c) = static_cast<T>(rng.uniform(-bound, bound));
    auto b = bias(l);
    for (Eigen::Index r = 0; r < b.size(); ++r) b(r) = static_cast<T>(rng.uniform(-bound, bound));
  }
  grads_.setZero();
}

template <typename T>
Eigen::Map<MatrixT<T>> Mlp<T>::weight(int layer) {
  return Eigen::Map<MatrixT<T>>(params_.data() + weight_offset(layer), sizes_[layer + 1], sizes_[layer]);
}
template <typename T>
Eigen::Map<const MatrixT<T>> Mlp<T>::weight(int layer) const {
  return Eigen::Map<const MatrixT<T>>(params_.data() + weight_offset(layer), sizes_[layer + 1], sizes_[layer]);
}
template <typename T>
Eigen::Map<VectorT<T>> Mlp<T>::bias(int layer) {
  return Eigen::Map<VectorT<T>>(params_.data() + bias_offset(layer), sizes_[layer + 1]);
}
template <typename T>
Eigen::Map<const VectorT<T>> Mlp<T>::bias(int layer) const {
  return Eigen::Map<const VectorT<T>>(params_.data() + bias_offset(layer), sizes_[layer + 1]);
}

template <typename T>
void Mlp<T>::forward(MlpTape<T>& tape) const {
  if (tape.input_.rows() != input_size()) {
    throw std::invalid_argument("Mlp::forward: input has " + std::to_string(tape.input_.rows()) + " rows, network takes " +
                                std::to_string(input_size()));
  }
  const Eigen::Index batch = tape.input_.cols();
  tape.outputs_.resize(num_layers());
  tape.gradients_.resize(num_layers());
  for (int l = 0; l < num_layers(); ++l) {
    MatrixT<T>& y = tape.outputs_[l];
    ensure_shape(y, sizes_[l + 1], batch);
    const MatrixT<T>& x = l == 0 ? tape.input_ : tape.outputs_[l - 1];
    dense_forward<T>(weight(l), bias(l), x, y);
    if (l + 1 < num_layers()) relu_forward(y);
  }
}

template <typename T>
void Mlp<T>::backward(MlpTape<T>& tape, const MatrixT<T>& d_output, MatrixT<T>* d_input,
                      bool accumulate_parameter_gradients) {
  backward_into(tape, d_output, d_input, accumulate_parameter_gradients ? &grads_ : nullptr);
}

template <typename T>
void Mlp<T>::backward_into(MlpTape<T>& tape, const MatrixT<T>& d_output, MatrixT<T>* d_input,
                           VectorT<T>* gradients, bool accumulate) const {
  const Eigen::Index batch = tape.input_.cols();
  if (static_cast<int>(tape.outputs_.size()) != num_layers() || d_output.rows() != output_size() ||
      d_output.cols() != batch) {
    throw std::invalid_argument("Mlp::backward: gradient shape does not match the recorded forward pass");
  }
  if (gradients != nullptr && gradients->size() != params_.size()) {
    throw std::invalid_argument("Mlp::backward: gradient buffer has the wrong size");
  }
  for (int l = num_layers() - 1; l >= 0; --l) {
    const MatrixT<T>& dy = l == num_layers() - 1 ? d_output : tape.gradients_[l];
    const MatrixT<T>& x = l == 0 ? tape.input_ : tape.outputs_[l - 1];
    MatrixT<T>* dx = nullptr;
    if (l > 0) {
      dx = &tape.gradients_[l - 1];
      ensure_shape(*dx, sizes_[l], batch);
    } else if (d_input != nullptr) {
      dx = d_input;
      ensure_shape(*dx, sizes_[0], batch);
    }
    if (gradients != nullptr) {
      Eigen::Map<MatrixT<T>> gw(gradients->data() + weight_offset(l), sizes_[l + 1], sizes_[l]);
      Eigen::Map<VectorT<T>> gb(gradients->data() + bias_offset(l), sizes_[l + 1]);
      dense_backward<T>(weight(l), gw, gb, x, dy, dx, accumulate);
    } else if (dx != nullptr) {
      gemm(weight(l), Op::kTranspose, dy, Op::kNone, T(0), *dx);
    }
    if (l > 0) relu_backward(tape.outputs_[l - 1], tape.gradients_[l - 1]);
  }
}

template <typename T>
void Mlp<T>::save(ByteWriter& out) const {
  out.put_array(sizes_.data(), sizes_.size());
  out.put_array(params_.data(), static_cast<size_t>(params_.size()));
}

template <typename T>
void Mlp<T>::load(ByteReader& in, const std::string& name) {
  std::vector<int> sizes(sizes_.size());
  in.get_array(sizes.data(), sizes.size(), (name + " layer sizes").c_str());
  if (sizes != sizes_) throw std::runtime_error("serialised " + name + " has different layer sizes");
  VectorT<T> params(params_.size());
  in.get_array(params.data(), static_cast<size_t>(params.size()), (name + " parameters").c_str());
  require_finite(params.data(), static_cast<size_t>(params.size()), "serialised " + name + " parameters");
  params_ = params;
}

template <typename T>
void polyak_average(Mlp<T>& target, const Mlp<T>& source, T tau) {
  if (target.sizes() != source.sizes()) throw std::invalid_argument("polyak_average: networks differ in shape");
  target.parameters() = tau * source.parameters() + (T(1) - tau) * target.parameters();
}

template class Mlp<float>;
template class Mlp<double>;
template void polyak_average<float>(Mlp<float>&, const Mlp<float>&, float);
template void polyak_average<double>(Mlp<double>&, const Mlp<double>&, double);

}  // namespace opac
