// The learner's networks under representation: sale (TD7's SALE, Fujimoto
// et al. 2023), and their passes over one slice of a batch, which the
// update rule (update_rule.cpp) calls where it calls CriticEnsemble's and
// the actors' without SALE:
//
//   encoder             zs = f(s), zsa = g(zs, a) (sale.hpp), trained first in
//                       every update on  mean (g(f(s), a) - stopgrad(f(s')))^2;
//   fixed encoder       a copy of the encoder, whose embeddings the critics'
//                       loss and the actor read: zs = f~(s), zsa = g~(zs, a);
//   fixed target        the copy before it, whose embeddings the target reads:
//   encoder             zs' = f~'(s'), zsa' = g~'(zs', a');
//   critics Q_k(s, a, zsa, zs) and their targets; the actor pi(s, zs) and
//   its target (if the preset keeps one), deterministic (TD7) or a squashed
//   Gaussian (opac_sale).
//
// Every target_refresh_interval updates refresh_encoders() copies the fixed
// encoder into the fixed target and the encoder into the fixed encoder, in
// that order (TD7's). The critic and actor targets follow their networks as
// the learner's target_update says (Polyak, or hard copies at the same
// refresh). Each network is a list of Mlp parts (sale.hpp) and each part
// has its own Adam; the learner steps, lists and saves them part by part.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "opac/learner/critic_ensemble.hpp"
#include "opac/learner/sale.hpp"
#include "opac/nn/adam.hpp"

namespace opac {

class Random;

// The passes of one slice of a batch, with their gradients.
template <typename T>
struct SaleWork {
  // The encoder's loss: its zs(s') without gradient, then its own passes.
  SaleStatePass<T> next_zs;
  SaleEncoderWorkspace<T> encoder;
  T encoder_loss = 0;
  // The target: the fixed target encoder's zs' = f~'(s') and zsa' of (zs', a'),
  // the actor target's pass, the target critics' passes.
  SaleStatePass<T> target_zs;
  SaleStateActionPass<T> target_zsa;
  SaleActorPass<T> target_actor;
  std::vector<SaleCriticPass<T>> target_critics;
  // The fixed encoder's zs = f~(s), which the critics' loss and the actor
  // read (zs_current: computed for this slice's observations since they were
  // set), and zsa of the batch's actions.
  SaleStatePass<T> zs;
  bool zs_current = false;
  SaleStateActionPass<T> zsa;
  std::vector<SaleCriticPass<T>> critics;
  std::vector<SaleGradients<T>> critic_gradients;
  MatrixT<T> d_q;        // 1 x batch scratch: a TD error, then its dL/dQ_k
  RowVectorT<T> d_q_row;  // the same as a row
  // The actor's loss: pi(s, zs), the fixed encoder's zsa of its actions, the
  // critics at them, and dL/dzsa summed over those critics.
  SaleActorPass<T> actor;
  SaleStateActionPass<T> policy_zsa;
  std::vector<SaleCriticPass<T>> policy_critics;
  MatrixT<T> d_zsa;
  bool any_d_zsa = false;
  SaleGradients<T> actor_gradients;
};

template <typename T>
class SaleModel {
 public:
  // The sizes, num_critics critics, the actor's kind (gaussian: 2 act_dim
  // outputs) and whether it has a target.
  SaleModel(const SaleSizes& sizes, int num_critics, bool gaussian_actor, bool actor_target);

  // Initialises, in this order, the encoder, every critic and the actor
  // (PyTorch's default), and makes every copy (fixed encoders, targets) equal
  // to its network, as TD7 starts.
  void initialize(Random& rng);

  const SaleSizes& sizes() const { return sizes_; }
  int num_critics() const { return static_cast<int>(critics_.size()); }
  bool gaussian_actor() const { return actor_.outputs() != sizes_.act_dim; }

  SaleEncoder<T>& encoder() { return encoder_; }
  const SaleEncoder<T>& encoder() const { return encoder_; }
  SaleEncoder<T>& fixed_encoder() { return fixed_; }
  const SaleEncoder<T>& fixed_encoder() const { return fixed_; }
  SaleEncoder<T>& fixed_target_encoder() { return fixed_target_; }
  const SaleEncoder<T>& fixed_target_encoder() const { return fixed_target_; }
  SaleCritic<T>& critic(int i) { return critics_.at(i); }
  const SaleCritic<T>& critic(int i) const { return critics_.at(i); }
  SaleCritic<T>& critic_target(int i) { return critic_targets_.at(i); }
  const SaleCritic<T>& critic_target(int i) const { return critic_targets_.at(i); }
  SaleActor<T>& actor() { return actor_; }
  const SaleActor<T>& actor() const { return actor_; }
  SaleActor<T>* actor_target() { return actor_target_ ? &*actor_target_ : nullptr; }
  const SaleActor<T>* actor_target() const { return actor_target_ ? &*actor_target_ : nullptr; }

  SaleWork<T> make_work() const;

  // The encoder's loss (sale.hpp's, scale = 1 / whole batch) on a slice,
  // into work.encoder.gradients; returns it.
  T encoder_loss(SaleWork<T>& work, const MatrixT<T>& obs, const MatrixT<T>& action, const MatrixT<T>& next_obs,
                 T scale) const;

  // The target actor's raw output at s' (the actor's without a target),
  // reading zs' of the fixed target encoder, which it computes.
  const MatrixT<T>& target_actor_output(SaleWork<T>& work, const MatrixT<T>& next_obs) const;
  // q(k, b) = Q'_k(s'_b, a'_b, zsa'_b, zs'_b) of every target critic, after
  // target_actor_output() on the same s'.
  void evaluate_targets(SaleWork<T>& work, const MatrixT<T>& next_obs, const MatrixT<T>& target_action,
                        MatrixT<T>& q) const;
  // The critics' loss sum_k critic_td_loss(Q_k(s, a, zsa, zs) - y) with
  // zsa, zs of the fixed encoder, into work.critic_gradients; td_max as
  // CriticEnsemble::loss_and_gradients gives it.
  T critic_loss(SaleWork<T>& work, const MatrixT<T>& obs, const MatrixT<T>& action, const RowVectorT<T>& y, T scale,
                const CriticLoss& how, RowVectorT<T>* td_max) const;
  // Q_k(s, a) of the critic loss's pass (1 x batch), for the divergence checks.
  const MatrixT<T>& critic_value(const SaleWork<T>& work, int k) const { return work.critics[k].body.output(); }

  // zs = f~(s) of the fixed encoder into the work, which the critics at the
  // actor's actions (evaluate_for_policy) and the actor read; returned.
  const MatrixT<T>& fixed_zs(SaleWork<T>& work, const MatrixT<T>& obs) const;
  // The actor's raw output at s with zs of the fixed encoder (reused from
  // critic_loss() when current).
  const MatrixT<T>& actor_output(SaleWork<T>& work, const MatrixT<T>& obs) const;
  // q(k, b) = Q_k(s_b, a_b) for the first `count` critics at the actor's
  // actions, zsa of the fixed encoder; begins an action gradient.
  void evaluate_for_policy(SaleWork<T>& work, int count, const MatrixT<T>& obs, const MatrixT<T>& action,
                           MatrixT<T>& q) const;
  // d_action += dL/da along critic k's head, given d_q = dL/dQ_k; its
  // dL/dzsa is summed in the work for finish_action_gradient().
  void add_action_gradient(SaleWork<T>& work, int k, const RowVectorT<T>& d_q, MatrixT<T>& d_action) const;
  // d_action += the summed dL/dzsa through the fixed encoder's g into a: the
  // second path of a to Q (add_sale_action_gradient's, once for all critics).
  void finish_action_gradient(SaleWork<T>& work, MatrixT<T>& d_action) const;
  // The actor's parameter gradients given dL/d raw output, into
  // work.actor_gradients (written over).
  void actor_backward(SaleWork<T>& work, const MatrixT<T>& d_output) const;

  // The fixed target encoder <- the fixed encoder <- the encoder (TD7's
  // refresh of its copies, in this order).
  void refresh_encoders();

 private:
  SaleSizes sizes_;
  SaleEncoder<T> encoder_, fixed_, fixed_target_;
  std::vector<SaleCritic<T>> critics_, critic_targets_;
  SaleActor<T> actor_;
  std::optional<SaleActor<T>> actor_target_;
};

// Every part of `to` set to its part of `from` (same kind and sizes).
template <typename T>
void copy_parts(SaleParts<T>& to, const SaleParts<T>& from);

}  // namespace opac
