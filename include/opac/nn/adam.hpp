// Adam with bias correction, written as PyTorch's torch.optim.Adam computes it:
//   m <- b1 m + (1 - b1) g,   v <- b2 v + (1 - b2) g^2
//   p <- p - (lr / (1 - b1^t)) * m / (sqrt(v) / sqrt(1 - b2^t) + eps)
#pragma once

#include <cstdint>
#include <string>

#include "opac/nn/tensor.hpp"

namespace opac {

class ByteWriter;
class ByteReader;

struct AdamConfig {
  double learning_rate = 3e-4;
  double beta1 = 0.9;
  double beta2 = 0.999;
  double epsilon = 1e-8;
};

template <typename T>
class Adam {
 public:
  Adam(Eigen::Index num_params, const AdamConfig& config);

  // One step on `params` with gradient `grads` (both num_params long).
  void step(Eigen::Ref<VectorT<T>> params, const Eigen::Ref<const VectorT<T>>& grads);

  // The same step in parts, for a team sharing one network: begin_step()
  // once, then step_range() on disjoint ranges that together cover every
  // parameter, in any order and from several threads at once. `params` and
  // `grads` point at element 0. Any cut into ranges gives the same bits;
  // they are step()'s but for the square root, which is the exact one here
  // (a parameter may differ in its last bit). For float on AVX-512 each
  // range is one fused pass (update_kernels.hpp).
  void begin_step();
  void step_range(Eigen::Index begin, Eigen::Index end, T* params, const T* grads);

  int64_t steps() const { return t_; }
  const VectorT<T>& first_moment() const { return m_; }
  const VectorT<T>& second_moment() const { return v_; }
  const AdamConfig& config() const { return config_; }

  void save(ByteWriter& out) const;
  // Throws, leaving the state unchanged, if the stored size differs.
  void load(ByteReader& in, const std::string& name);

 private:
  AdamConfig config_;
  VectorT<T> m_;
  VectorT<T> v_;
  int64_t t_ = 0;
  // Of the step begun by begin_step().
  T step_size_ = 0;
  T inv_sqrt_bias2_ = 0;
};

}  // namespace opac
