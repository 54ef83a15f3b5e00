#include "opac/learner/sale_model.hpp"

#include <stdexcept>
#include <string>

#include "opac/util/random.hpp"

namespace opac {

template <typename T>
void copy_parts(SaleParts<T>& to, const SaleParts<T>& from) {
  if (to.num_parts() != from.num_parts()) throw std::invalid_argument("copy_parts: the networks differ in their parts");
  for (int i = 0; i < to.num_parts(); ++i) copy_parameters(to.part(i), from.part(i));
}

template <typename T>
SaleModel<T>::SaleModel(const SaleSizes& sizes, int num_critics, bool gaussian_actor, bool actor_target)
    : sizes_(sizes),
      encoder_(sizes),
      fixed_(sizes),
      fixed_target_(sizes),
      actor_(sizes, gaussian_actor ? 2 * sizes.act_dim : sizes.act_dim) {
  if (num_critics < 1) throw std::invalid_argument("SaleModel: num_critics must be at least 1");
  critics_.assign(num_critics, SaleCritic<T>(sizes));
  critic_targets_.assign(num_critics, SaleCritic<T>(sizes));
  if (actor_target) actor_target_ = actor_;
}

template <typename T>
void SaleModel<T>::initialize(Random& rng) {
  encoder_.initialize(rng);
  copy_parts(fixed_, encoder_);
  copy_parts(fixed_target_, encoder_);
  for (int i = 0; i < num_critics(); ++i) {
    critics_[i].initialize(rng);
    copy_parts(critic_targets_[i], critics_[i]);
  }
  actor_.initialize(rng);
  if (actor_target_) copy_parts(*actor_target_, actor_);
}

template <typename T>
SaleWork<T> SaleModel<T>::make_work() const {
  SaleWork<T> w;
  w.encoder = encoder_.make_workspace();
  w.target_critics.resize(num_critics());
  w.critics.resize(num_critics());
  w.policy_critics.resize(num_critics());
  for (const SaleCritic<T>& c : critics_) w.critic_gradients.push_back(c.make_gradients());
  w.actor_gradients = actor_.make_gradients();
  return w;
}

template <typename T>
T SaleModel<T>::encoder_loss(SaleWork<T>& work, const MatrixT<T>& obs, const MatrixT<T>& action,
                             const MatrixT<T>& next_obs, T scale) const {
  // The target of the prediction, zs(s') of the encoder being trained, held
  // fixed (TD7: computed under no_grad).
  const MatrixT<T>& next_zs = encoder_.zs(next_obs, work.next_zs);
  work.encoder_loss = encoder_.loss_and_gradients(work.encoder, obs, action, next_zs, scale);
  return work.encoder_loss;
}

template <typename T>
const MatrixT<T>& SaleModel<T>::target_actor_output(SaleWork<T>& work, const MatrixT<T>& next_obs) const {
  const MatrixT<T>& zs = fixed_target_.zs(next_obs, work.target_zs);
  const SaleActor<T>& policy = actor_target_ ? *actor_target_ : actor_;
  return policy.forward_output(next_obs, zs, work.target_actor);
}

template <typename T>
void SaleModel<T>::evaluate_targets(SaleWork<T>& work, const MatrixT<T>& next_obs, const MatrixT<T>& target_action,
                                    MatrixT<T>& q) const {
  if (work.target_zs.zs.cols() != next_obs.cols()) {
    throw std::invalid_argument("SaleModel::evaluate_targets: target_actor_output() has not run on these s'");
  }
  const MatrixT<T>& zsa = fixed_target_.zsa(work.target_zs.zs, target_action, work.target_zsa);
  ensure_shape(q, num_critics(), next_obs.cols());
  for (int i = 0; i < num_critics(); ++i) {
    q.row(i) = critic_targets_[i].forward(next_obs, target_action, zsa, work.target_zs.zs, work.target_critics[i]);
  }
}

template <typename T>
T SaleModel<T>::critic_loss(SaleWork<T>& work, const MatrixT<T>& obs, const MatrixT<T>& action,
                            const RowVectorT<T>& y, T scale, const CriticLoss& how, RowVectorT<T>* td_max) const {
  const Eigen::Index batch = obs.cols();
  if (y.cols() != batch) throw std::invalid_argument("SaleModel::critic_loss: target batch size differs");
  if (td_max != nullptr) {
    ensure_shape(*td_max, 1, batch);
    td_max->setZero();
  }
  const MatrixT<T>& zs = fixed_.zs(obs, work.zs);
  work.zs_current = true;
  const MatrixT<T>& zsa = fixed_.zsa(zs, action, work.zsa);
  T loss = 0;
  for (int i = 0; i < num_critics(); ++i) {
    work.d_q = critics_[i].forward(obs, action, zsa, zs, work.critics[i]) - y;
    loss += critic_td_loss(how, scale, work.d_q, td_max);
    work.d_q_row = work.d_q;
    critics_[i].backward(work.critics[i], work.d_q_row, work.critic_gradients[i], /*accumulate=*/false);
  }
  return loss;
}

template <typename T>
const MatrixT<T>& SaleModel<T>::fixed_zs(SaleWork<T>& work, const MatrixT<T>& obs) const {
  fixed_.zs(obs, work.zs);
  work.zs_current = true;
  return work.zs.zs;
}

template <typename T>
const MatrixT<T>& SaleModel<T>::actor_output(SaleWork<T>& work, const MatrixT<T>& obs) const {
  if (!work.zs_current || work.zs.zs.cols() != obs.cols()) fixed_zs(work, obs);
  return actor_.forward_output(obs, work.zs.zs, work.actor);
}

template <typename T>
void SaleModel<T>::evaluate_for_policy(SaleWork<T>& work, int count, const MatrixT<T>& obs,
                                       const MatrixT<T>& action, MatrixT<T>& q) const {
  if (count < 1 || count > num_critics()) throw std::invalid_argument("SaleModel: bad critic count for the policy");
  if (!work.zs_current || work.zs.zs.cols() != obs.cols()) {
    throw std::invalid_argument("SaleModel::evaluate_for_policy: actor_output() has not run on these s");
  }
  const MatrixT<T>& zsa = fixed_.zsa(work.zs.zs, action, work.policy_zsa);
  ensure_shape(q, count, obs.cols());
  for (int i = 0; i < count; ++i) {
    q.row(i) = critics_[i].forward(obs, action, zsa, work.zs.zs, work.policy_critics[i]);
  }
  ensure_shape(work.d_zsa, sizes_.zs_dim, obs.cols());
  work.d_zsa.setZero();
  work.any_d_zsa = false;
}

template <typename T>
void SaleModel<T>::add_action_gradient(SaleWork<T>& work, int k, const RowVectorT<T>& d_q,
                                       MatrixT<T>& d_action) const {
  SaleCriticPass<T>& pass = work.policy_critics.at(k);
  critics_[k].add_input_gradients(pass, d_q, d_action, pass.d_zsa);
  work.d_zsa += pass.d_zsa;
  work.any_d_zsa = true;
}

template <typename T>
void SaleModel<T>::finish_action_gradient(SaleWork<T>& work, MatrixT<T>& d_action) const {
  if (!work.any_d_zsa) return;
  fixed_.add_action_gradient(work.policy_zsa, work.d_zsa, d_action);
}

template <typename T>
void SaleModel<T>::actor_backward(SaleWork<T>& work, const MatrixT<T>& d_output) const {
  actor_.backward_output(work.actor, d_output, work.actor_gradients, /*accumulate=*/false);
}

template <typename T>
void SaleModel<T>::refresh_encoders() {
  copy_parts(fixed_target_, fixed_);
  copy_parts(fixed_, encoder_);
}

template void copy_parts<float>(SaleParts<float>&, const SaleParts<float>&);
template void copy_parts<double>(SaleParts<double>&, const SaleParts<double>&);
template class SaleModel<float>;
template class SaleModel<double>;

}  // namespace opac
