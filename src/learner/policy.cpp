#include "opac/learner/policy.hpp"

#include <cmath>
#include <stdexcept>

namespace opac {

Policy::Policy(const Mlp<float>& actor_network, ActorKind kind, int act_dim)
    : net_(actor_network), kind_(kind), act_dim_(act_dim) {
  const int expected = kind == ActorKind::kGaussian ? 2 * act_dim : act_dim;
  if (net_.output_size() != expected) throw std::invalid_argument("Policy: actor network does not fit act_dim");
}

void Policy::act(const std::vector<double>& obs, std::vector<double>& action) {
  if (obs.size() != static_cast<size_t>(obs_dim())) {
    throw std::invalid_argument("Policy::act: observation has " + std::to_string(obs.size()) + " values, expected " +
                                std::to_string(obs_dim()));
  }
  ensure_shape(tape_.input(), obs_dim(), 1);
  for (int i = 0; i < obs_dim(); ++i) tape_.input()(i, 0) = static_cast<float>(obs[i]);
  net_.forward(tape_);
  action.resize(act_dim_);
  // Both kinds: the first act_dim outputs through tanh (the Gaussian's mean).
  for (int k = 0; k < act_dim_; ++k) action[k] = std::tanh(static_cast<double>(tape_.output()(k, 0)));
}

}  // namespace opac
