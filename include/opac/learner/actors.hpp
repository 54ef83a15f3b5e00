// The two policy networks.
//
// GaussianActor: s -> (mean, log-std pre-activation) per action dimension;
// log-std = min + (max - min) (tanh(z) + 1) / 2 (the tanh squashing, not a
// clamp); u = mean + std * eps (reparameterised), action a = tanh(u), and
//   log pi(a|s) = sum_k [ log N(u_k; mean_k, std_k) - log(1 - tanh(u_k)^2) ]
// with the stable form log(1 - tanh(u)^2) = 2 (log 2 - u - softplus(-2u)).
// The deterministic action is tanh(mean).
//
// DeterministicActor (TD3): a = tanh(network(s)).
#pragma once

#include <vector>

#include "opac/nn/mlp.hpp"

namespace opac {

// One reparameterised sample for a batch, with what the backward pass needs.
template <typename T>
struct GaussianSample {
  MlpTape<T> tape;        // tape.input() holds the observations
  MatrixT<T> noise;       // eps ~ N(0, 1), act x batch
  MatrixT<T> mean;        // act x batch
  MatrixT<T> log_std;     // act x batch, after squashing
  MatrixT<T> std;         // act x batch
  MatrixT<T> action;      // tanh(u), act x batch
  RowVectorT<T> log_prob; // 1 x batch
  MatrixT<T> d_output;    // scratch for the backward pass
};

// The squashed Gaussian of a network's output `out` (2 act_dim x batch:
// the means, then the log-std pre-activations), for any network that
// outputs one (GaussianActor's, SALE's Gaussian actor): from s.noise it
// fills s.mean, log_std, std, action and log_prob. s.tape is not read.
template <typename T>
void squashed_gaussian_sample(const MatrixT<T>& out, int act_dim, T log_std_min, T log_std_max, GaussianSample<T>& s);

// s.d_output = dL/d out for that sample, given dL/d action and dL/d log_prob.
template <typename T>
void squashed_gaussian_output_gradient(const MatrixT<T>& out, int act_dim, T log_std_min, T log_std_max,
                                       GaussianSample<T>& s, const MatrixT<T>& d_action,
                                       const RowVectorT<T>& d_log_prob);

template <typename T>
class GaussianActor {
 public:
  GaussianActor(int obs_dim, int act_dim, const std::vector<int>& hidden, T log_std_min, T log_std_max);

  Mlp<T>& network() { return net_; }
  const Mlp<T>& network() const { return net_; }
  int act_dim() const { return act_dim_; }

  // Reads s.tape.input() (observations) and s.noise; fills mean, log_std,
  // std, action and log_prob.
  void sample(GaussianSample<T>& s) const;

  // tanh(mean) for the observations in tape.input(), into `action`.
  void deterministic(MlpTape<T>& tape, MatrixT<T>& action) const;

  // Accumulates parameter gradients of a loss L given dL/d action
  // (act x batch) and dL/d log_prob (1 x batch) for the sample `s`.
  void backward(GaussianSample<T>& s, const MatrixT<T>& d_action, const RowVectorT<T>& d_log_prob);
  // The same, adding into `gradients` (network().parameters().size() long),
  // or writing over it when accumulate is false.
  void backward_into(GaussianSample<T>& s, const MatrixT<T>& d_action, const RowVectorT<T>& d_log_prob,
                     VectorT<T>& gradients, bool accumulate = true) const;

 private:
  int act_dim_;
  T log_std_min_;
  T log_std_max_;
  Mlp<T> net_;
};

template <typename T>
class DeterministicActor {
 public:
  DeterministicActor(int obs_dim, int act_dim, const std::vector<int>& hidden);

  Mlp<T>& network() { return net_; }
  const Mlp<T>& network() const { return net_; }
  int act_dim() const { return act_dim_; }

  // tanh(network(tape.input())) into `action`.
  void forward(MlpTape<T>& tape, MatrixT<T>& action) const;

  // Accumulates parameter gradients given dL/d action for the pass in `tape`
  // whose result was `action`; d_output is scratch.
  void backward(MlpTape<T>& tape, const MatrixT<T>& action, const MatrixT<T>& d_action, MatrixT<T>& d_output);
  // The same, adding into `gradients` (network().parameters().size() long),
  // or writing over it when accumulate is false.
  void backward_into(MlpTape<T>& tape, const MatrixT<T>& action, const MatrixT<T>& d_action, MatrixT<T>& d_output,
                     VectorT<T>& gradients, bool accumulate = true) const;

 private:
  int act_dim_;
  Mlp<T> net_;
};

// Numerically stable log(1 + exp(x)).
template <typename T>
T softplus(T x);

}  // namespace opac
