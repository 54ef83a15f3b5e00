#include "opac/learner/actors.hpp"

#include <cmath>
#include <stdexcept>

namespace opac {
namespace {

std::vector<int> layer_sizes(int input, const std::vector<int>& hidden, int output) {
  std::vector<int> sizes{input};
  sizes.insert(sizes.end(), hidden.begin(), hidden.end());
  sizes.push_back(output);
  return sizes;
}

}  // namespace

template <typename T>
T softplus(T x) {
  return std::max(x, T(0)) + std::log1p(std::exp(-std::abs(x)));
}

template <typename T>
GaussianActor<T>::GaussianActor(int obs_dim, int act_dim, const std::vector<int>& hidden, T log_std_min,
                                T log_std_max)
    : act_dim_(act_dim),
      log_std_min_(log_std_min),
      log_std_max_(log_std_max),
      net_(layer_sizes(obs_dim, hidden, 2 * act_dim)) {
  if (!(log_std_min < log_std_max)) throw std::invalid_argument("GaussianActor: log_std_min must be below log_std_max");
}

template <typename T>
void squashed_gaussian_sample(const MatrixT<T>& out, int act_dim, T log_std_min, T log_std_max, GaussianSample<T>& s) {
  const Eigen::Index batch = out.cols();
  if (out.rows() != 2 * act_dim) throw std::invalid_argument("squashed_gaussian_sample: the output must be 2 act_dim rows");
  if (s.noise.rows() != act_dim || s.noise.cols() != batch) {
    throw std::invalid_argument("GaussianActor::sample: noise must be act_dim x batch");
  }
  ensure_shape(s.mean, act_dim, batch);
  ensure_shape(s.log_std, act_dim, batch);
  ensure_shape(s.std, act_dim, batch);
  ensure_shape(s.action, act_dim, batch);
  ensure_shape(s.log_prob, 1, batch);
  const T half_range = T(0.5) * (log_std_max - log_std_min);
  const T log_sqrt_2pi = T(0.5 * std::log(2.0 * M_PI));
  const T log2 = T(std::log(2.0));
  for (Eigen::Index b = 0; b < batch; ++b) {
    T lp = 0;
    for (int k = 0; k < act_dim; ++k) {
      const T mu = out(k, b);
      const T log_std = log_std_min + half_range * (std::tanh(out(act_dim + k, b)) + T(1));
      const T sd = std::exp(log_std);
      const T eps = s.noise(k, b);
      const T u = mu + sd * eps;
      s.mean(k, b) = mu;
      s.log_std(k, b) = log_std;
      s.std(k, b) = sd;
      s.action(k, b) = std::tanh(u);
      lp += T(-0.5) * eps * eps - log_std - log_sqrt_2pi - T(2) * (log2 - u - softplus(T(-2) * u));
    }
    s.log_prob(b) = lp;
  }
}

template <typename T>
void squashed_gaussian_output_gradient(const MatrixT<T>& out, int act_dim, T log_std_min, T log_std_max,
                                       GaussianSample<T>& s, const MatrixT<T>& d_action,
                                       const RowVectorT<T>& d_log_prob) {
  const Eigen::Index batch = s.action.cols();
  ensure_shape(s.d_output, 2 * act_dim, batch);
  const T half_range = T(0.5) * (log_std_max - log_std_min);
  for (Eigen::Index b = 0; b < batch; ++b) {
    for (int k = 0; k < act_dim; ++k) {
      const T a = s.action(k, b);
      // u = mean + std * eps; dL/du through a = tanh(u) and through the
      // tanh correction, d/du[-log(1 - tanh(u)^2)] = 2 tanh(u).
      const T d_u = d_action(k, b) * (T(1) - a * a) + d_log_prob(b) * T(2) * a;
      // log N(u; mean, std) with u reparameterised is -eps^2/2 - log std - c,
      // so its only dependence on the parameters is the explicit -log std.
      const T d_log_std = d_u * s.std(k, b) * s.noise(k, b) - d_log_prob(b);
      const T t = std::tanh(out(act_dim + k, b));
      s.d_output(k, b) = d_u;
      s.d_output(act_dim + k, b) = d_log_std * half_range * (T(1) - t * t);
    }
  }
}

template <typename T>
void GaussianActor<T>::sample(GaussianSample<T>& s) const {
  net_.forward(s.tape);
  squashed_gaussian_sample(s.tape.output(), act_dim_, log_std_min_, log_std_max_, s);
}

template <typename T>
void GaussianActor<T>::deterministic(MlpTape<T>& tape, MatrixT<T>& action) const {
  net_.forward(tape);
  ensure_shape(action, act_dim_, tape.batch());
  action = tape.output().topRows(act_dim_).array().tanh().matrix();
}

template <typename T>
void GaussianActor<T>::backward(GaussianSample<T>& s, const MatrixT<T>& d_action, const RowVectorT<T>& d_log_prob) {
  backward_into(s, d_action, d_log_prob, net_.gradients());
}

template <typename T>
void GaussianActor<T>::backward_into(GaussianSample<T>& s, const MatrixT<T>& d_action,
                                     const RowVectorT<T>& d_log_prob, VectorT<T>& gradients,
                                     bool accumulate) const {
  squashed_gaussian_output_gradient(s.tape.output(), act_dim_, log_std_min_, log_std_max_, s, d_action, d_log_prob);
  net_.backward_into(s.tape, s.d_output, nullptr, &gradients, accumulate);
}

template <typename T>
DeterministicActor<T>::DeterministicActor(int obs_dim, int act_dim, const std::vector<int>& hidden)
    : act_dim_(act_dim), net_(layer_sizes(obs_dim, hidden, act_dim)) {}

template <typename T>
void DeterministicActor<T>::forward(MlpTape<T>& tape, MatrixT<T>& action) const {
  net_.forward(tape);
  ensure_shape(action, act_dim_, tape.batch());
  action = tape.output().array().tanh().matrix();
}

template <typename T>
void DeterministicActor<T>::backward(MlpTape<T>& tape, const MatrixT<T>& action, const MatrixT<T>& d_action,
                                     MatrixT<T>& d_output) {
  backward_into(tape, action, d_action, d_output, net_.gradients());
}

template <typename T>
void DeterministicActor<T>::backward_into(MlpTape<T>& tape, const MatrixT<T>& action, const MatrixT<T>& d_action,
                                          MatrixT<T>& d_output, VectorT<T>& gradients, bool accumulate) const {
  ensure_shape(d_output, act_dim_, action.cols());
  d_output = d_action.cwiseProduct((T(1) - action.array().square()).matrix());
  net_.backward_into(tape, d_output, nullptr, &gradients, accumulate);
}

template void squashed_gaussian_sample<float>(const MatrixT<float>&, int, float, float, GaussianSample<float>&);
template void squashed_gaussian_sample<double>(const MatrixT<double>&, int, double, double, GaussianSample<double>&);
template void squashed_gaussian_output_gradient<float>(const MatrixT<float>&, int, float, float, GaussianSample<float>&,
                                                       const MatrixT<float>&, const RowVectorT<float>&);
template void squashed_gaussian_output_gradient<double>(const MatrixT<double>&, int, double, double,
                                                        GaussianSample<double>&, const MatrixT<double>&,
                                                        const RowVectorT<double>&);
template float softplus<float>(float);
template double softplus<double>(double);
template class GaussianActor<float>;
template class GaussianActor<double>;
template class DeterministicActor<float>;
template class DeterministicActor<double>;

}  // namespace opac
