#include "opac/learner/policy.hpp"

#include <cmath>
#include <stdexcept>

#include "opac/nn/avg_l1_norm.hpp"
#include "opac/util/finite.hpp"

namespace opac {
namespace {

int actor_outputs(ActorKind kind, int act_dim) { return kind == ActorKind::kGaussian ? 2 * act_dim : act_dim; }

}  // namespace

Policy::Policy(const Mlp<float>& actor_network, ActorKind kind, int act_dim)
    : net_(actor_network), kind_(kind), act_dim_(act_dim) {
  if (net_.output_size() != actor_outputs(kind, act_dim)) {
    throw std::invalid_argument("Policy: actor network does not fit act_dim");
  }
}

Policy::Policy(const Mlp<float>& encoder_f, const Mlp<float>& actor_head, const Mlp<float>& actor_body,
               ActorKind kind, int act_dim)
    : net_(encoder_f), kind_(kind), act_dim_(act_dim) {
  sale_ = SaleParts{actor_head, actor_body, {}, {}, {}, {}};
  if (actor_head.input_size() != encoder_f.input_size() ||
      actor_body.input_size() != actor_head.output_size() + encoder_f.output_size()) {
    throw std::invalid_argument("Policy: the SALE actor's head, body and encoder do not fit together");
  }
  if (actor_body.output_size() != actor_outputs(kind, act_dim)) {
    throw std::invalid_argument("Policy: actor network does not fit act_dim");
  }
}

template <typename Self, typename F>
void Policy::for_each_network(Self& self, F&& f) {
  f(self.net_);
  if (self.sale_) {
    f(self.sale_->head);
    f(self.sale_->body);
  }
}

std::vector<float> Policy::parameters() const {
  std::vector<float> out;
  for_each_network(*this, [&out](const Mlp<float>& net) {
    out.insert(out.end(), net.parameters().data(), net.parameters().data() + net.parameters().size());
  });
  return out;
}

void Policy::set_parameters(const std::vector<float>& values) {
  size_t expected = 0;
  for_each_network(*this, [&expected](const Mlp<float>& net) { expected += static_cast<size_t>(net.parameters().size()); });
  if (values.size() != expected) {
    throw std::invalid_argument("Policy: " + std::to_string(values.size()) + " parameters given, the policy has " +
                                std::to_string(expected));
  }
  if (first_non_finite(values.data(), values.size()) < values.size()) {
    throw std::invalid_argument("Policy: a parameter given is not finite");
  }
  size_t at = 0;
  for_each_network(*this, [&values, &at](Mlp<float>& net) {
    const auto n = static_cast<size_t>(net.parameters().size());
    net.set_parameters(Eigen::Map<const VectorT<float>>(values.data() + at, static_cast<Eigen::Index>(n)));
    at += n;
  });
}

void Policy::act(const std::vector<double>& obs, std::vector<double>& action) {
  if (obs.size() != static_cast<size_t>(obs_dim())) {
    throw std::invalid_argument("Policy::act: observation has " + std::to_string(obs.size()) + " values, expected " +
                                std::to_string(obs_dim()));
  }
  ensure_shape(tape_.input(), obs_dim(), 1);
  for (int i = 0; i < obs_dim(); ++i) tape_.input()(i, 0) = static_cast<float>(obs[i]);
  net_.forward(tape_);
  const MatrixT<float>* out = &tape_.output();
  if (sale_) {
    // zs = AvgL1Norm(f(s)); the body reads [AvgL1Norm(head(s)); zs].
    SaleParts& p = *sale_;
    ensure_shape(p.zs, net_.output_size(), 1);
    avg_l1_norm_forward<float>(tape_.output(), p.zs, p.mean_abs);
    p.head_tape.input() = tape_.input();
    p.head.forward(p.head_tape);
    const int h = p.head.output_size();
    ensure_shape(p.body_tape.input(), p.body.input_size(), 1);
    avg_l1_norm_forward<float>(p.head_tape.output(), p.body_tape.input().topRows(h), p.mean_abs);
    p.body_tape.input().bottomRows(p.zs.rows()) = p.zs;
    p.body.forward(p.body_tape);
    out = &p.body_tape.output();
  }
  action.resize(act_dim_);
  // Both kinds: the first act_dim outputs through tanh (the Gaussian's mean).
  for (int k = 0; k < act_dim_; ++k) action[k] = std::tanh(static_cast<double>((*out)(k, 0)));
}

}  // namespace opac
