// A copy of a learner's actor that acts deterministically (tanh(mean) for
// the Gaussian actor, mu for the deterministic one): what evaluations run, on
// a snapshot taken between updates, so training can go on meanwhile, and
// what opac_policy runs on a robot.
//
// Without SALE the actor is one network of the observation. Under SALE
// (representation: sale) it reads the fixed encoder's embedding too:
//   zs = AvgL1Norm(f(s)), h = AvgL1Norm(head(s)), out = body([h; zs]),
// and the action is tanh of out's first act_dim rows.
#pragma once

#include <optional>
#include <vector>

#include "opac/nn/mlp.hpp"
#include "opac/learner/learner_config.hpp"

namespace opac {

class Policy {
 public:
  Policy(const Mlp<float>& actor_network, ActorKind kind, int act_dim);
  // Under SALE: the encoder's f, the actor's head and body.
  Policy(const Mlp<float>& encoder_f, const Mlp<float>& actor_head, const Mlp<float>& actor_body, ActorKind kind,
         int act_dim);

  int obs_dim() const { return net_.input_size(); }
  int act_dim() const { return act_dim_; }
  bool sale() const { return sale_.has_value(); }

  // Deterministic action in [-1, 1]^act_dim for one observation.
  void act(const std::vector<double>& obs, std::vector<double>& action);

  // Every network's parameters, one after the other (the actor; under SALE
  // the encoder's f, the actor's head, its body): what a policy checkpoint
  // keeps of a policy of this shape.
  std::vector<float> parameters() const;
  // Throws std::invalid_argument, changing nothing, for another count than
  // parameters() gives, or a non-finite value.
  void set_parameters(const std::vector<float>& values);

 private:
  // SALE's parts beside net_ (then f): the actor's head and body.
  struct SaleParts {
    Mlp<float> head, body;
    MlpTape<float> head_tape, body_tape;
    RowVectorT<float> mean_abs;
    MatrixT<float> zs;
  };
  // f(net) for each network, in parameters()'s order; Net is Mlp<float>
  // or const Mlp<float>, Self Policy or const Policy.
  template <typename Self, typename F>
  static void for_each_network(Self& self, F&& f);

  Mlp<float> net_;  // the actor, or under SALE the encoder's f
  ActorKind kind_;
  int act_dim_;
  MlpTape<float> tape_;
  std::optional<SaleParts> sale_;
};

}  // namespace opac
