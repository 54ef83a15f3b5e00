#include "opac/nn/adam.hpp"

#include <cmath>
#include <stdexcept>
#include <type_traits>

#include "opac/io/byte_stream.hpp"
#include "opac/nn/update_kernels.hpp"
#include "opac/util/finite.hpp"

namespace opac {

template <typename T>
Adam<T>::Adam(Eigen::Index num_params, const AdamConfig& config)
    : config_(config), m_(VectorT<T>::Zero(num_params)), v_(VectorT<T>::Zero(num_params)) {
  if (!(config.learning_rate > 0.0)) throw std::invalid_argument("Adam: learning_rate must be positive");
  if (!(config.beta1 >= 0.0 && config.beta1 < 1.0)) throw std::invalid_argument("Adam: beta1 must be in [0, 1)");
  if (!(config.beta2 >= 0.0 && config.beta2 < 1.0)) throw std::invalid_argument("Adam: beta2 must be in [0, 1)");
  if (!(config.epsilon > 0.0)) throw std::invalid_argument("Adam: epsilon must be positive");
}

template <typename T>
void Adam<T>::step(Eigen::Ref<VectorT<T>> params, const Eigen::Ref<const VectorT<T>>& grads) {
  if (params.size() != m_.size() || grads.size() != m_.size()) {
    throw std::invalid_argument("Adam::step: parameter count differs from the optimiser's");
  }
  begin_step();
  const T b1 = static_cast<T>(config_.beta1);
  const T b2 = static_cast<T>(config_.beta2);
  const T eps = static_cast<T>(config_.epsilon);
  m_ = b1 * m_ + (T(1) - b1) * grads;
  v_ = b2 * v_ + (T(1) - b2) * grads.cwiseAbs2();
  params.array() -= step_size_ * m_.array() / (v_.array().sqrt() * inv_sqrt_bias2_ + eps);
}

template <typename T>
void Adam<T>::begin_step() {
  ++t_;
  const double bias1 = 1.0 - std::pow(config_.beta1, static_cast<double>(t_));
  const double bias2 = 1.0 - std::pow(config_.beta2, static_cast<double>(t_));
  step_size_ = static_cast<T>(config_.learning_rate / bias1);
  inv_sqrt_bias2_ = static_cast<T>(1.0 / std::sqrt(bias2));
}

template <typename T>
void Adam<T>::step_range(Eigen::Index begin, Eigen::Index end, T* params, const T* grads) {
  if (begin < 0 || end > m_.size() || begin > end) throw std::invalid_argument("Adam::step_range: range outside the parameters");
  const T b1 = static_cast<T>(config_.beta1);
  const T b2 = static_cast<T>(config_.beta2);
  const T eps = static_cast<T>(config_.epsilon);
  if constexpr (std::is_same<T, float>::value) {
    if (avx512::available()) {
      avx512::adam(params + begin, m_.data() + begin, v_.data() + begin, grads + begin, end - begin, b1, b2,
                   step_size_, inv_sqrt_bias2_, eps);
      return;
    }
  }
  const T c1 = T(1) - b1, c2 = T(1) - b2;
  T* m = m_.data();
  T* v = v_.data();
  for (Eigen::Index j = begin; j < end; ++j) {
    m[j] = b1 * m[j] + c1 * grads[j];
    v[j] = b2 * v[j] + c2 * (grads[j] * grads[j]);
    params[j] -= step_size_ * m[j] / (std::sqrt(v[j]) * inv_sqrt_bias2_ + eps);
  }
}

template <typename T>
void Adam<T>::save(ByteWriter& out) const {
  out.put(t_);
  out.put_array(m_.data(), static_cast<size_t>(m_.size()));
  out.put_array(v_.data(), static_cast<size_t>(v_.size()));
}

template <typename T>
void Adam<T>::load(ByteReader& in, const std::string& name) {
  const auto t = in.get<int64_t>();
  if (t < 0) throw std::runtime_error("serialised " + name + " optimiser has a negative step count");
  VectorT<T> m(m_.size()), v(v_.size());
  in.get_array(m.data(), static_cast<size_t>(m.size()), (name + " optimiser first moment").c_str());
  in.get_array(v.data(), static_cast<size_t>(v.size()), (name + " optimiser second moment").c_str());
  require_finite(m.data(), static_cast<size_t>(m.size()), "serialised " + name + " optimiser first moment");
  require_finite(v.data(), static_cast<size_t>(v.size()), "serialised " + name + " optimiser second moment");
  if (v.size() > 0 && v.minCoeff() < T(0)) {
    throw std::runtime_error("serialised " + name + " optimiser second moment holds a negative value");
  }
  t_ = t;
  m_ = std::move(m);
  v_ = std::move(v);
}

bool avx512::available() {
  static const bool yes = __builtin_cpu_supports("avx512f");
  return yes;
}

template class Adam<float>;
template class Adam<double>;

}  // namespace opac
