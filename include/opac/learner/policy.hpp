// A copy of a learner's actor that acts deterministically (tanh(mean) for
// the Gaussian actor, mu for the deterministic one): what evaluations run, on
// a snapshot taken between updates, so training can go on meanwhile.
#pragma once

#include <vector>

#include "opac/nn/mlp.hpp"
#include "opac/learner/learner_config.hpp"

namespace opac {

class Policy {
 public:
  Policy(const Mlp<float>& actor_network, ActorKind kind, int act_dim);

  int obs_dim() const { return net_.input_size(); }
  int act_dim() const { return act_dim_; }

  // Deterministic action in [-1, 1]^act_dim for one observation.
  void act(const std::vector<double>& obs, std::vector<double>& action);

 private:
  Mlp<float> net_;
  ActorKind kind_;
  int act_dim_;
  MlpTape<float> tape_;
};

}  // namespace opac
