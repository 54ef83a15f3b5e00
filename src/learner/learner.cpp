// The learner around its update rule: construction and initialisation, the
// batch cut into one slice per thread (scatter), the divergence diagnostics,
// the parts of update() on a whole batch for the tests, act(), and the
// networks. The update rule itself (Algorithm 1) is update_rule.cpp, the
// gradient steps gradient_steps_fp32.cpp and gradient_steps_bf16.cpp, the
// state's bytes learner_state.cpp.
#include "opac/learner/learner.hpp"

#include <cmath>
#include <cstring>
#include <stdexcept>
#include <type_traits>

#include "opac/nn/gemm_bf16.hpp"
#include "opac/util/blas_threads.hpp"
#include "opac/util/finite.hpp"

namespace opac {
namespace {

template <typename T>
const LearnerConfig& validated(const LearnerConfig& c) {
  c.validate();
  if (c.precision == Precision::kBf16) {
    if (!std::is_same<T, float>::value) {
      throw std::invalid_argument("learner config: precision bf16 needs the float learner");
    }
    bf16::require_support();
  }
  return c;
}

// The gradient steps of the configuration's precision (bf16: float only,
// refused before by validated()).
template <typename T>
std::unique_ptr<GradientSteps<T>> make_gradient_steps(const LearnerConfig& c, ForkJoin& team) {
  if constexpr (std::is_same<T, float>::value) {
    if (c.precision == Precision::kBf16) return make_bf16_gradient_steps(team, c.threads);
  }
  return make_fp32_gradient_steps<T>(c.threads);
}

bool sale_config(const LearnerConfig& c) { return c.representation == Representation::kSale; }

SaleSizes sale_sizes(const LearnerConfig& c) {
  SaleSizes s;
  s.obs_dim = c.obs_dim;
  s.act_dim = c.act_dim;
  s.zs_dim = c.sale_zs_dim;
  s.hidden = c.sale_hidden;
  return s;
}

// The plain actor's parameters (none under SALE, whose parts have Adams of their own).
Eigen::Index actor_param_count(const LearnerConfig& c) {
  if (sale_config(c)) return 0;
  std::vector<int> sizes{c.obs_dim};
  sizes.insert(sizes.end(), c.hidden.begin(), c.hidden.end());
  sizes.push_back(c.actor_kind == ActorKind::kGaussian ? 2 * c.act_dim : c.act_dim);
  Eigen::Index n = 0;
  for (size_t l = 0; l + 1 < sizes.size(); ++l) n += static_cast<Eigen::Index>(sizes[l]) * sizes[l + 1] + sizes[l + 1];
  return n;
}

}  // namespace

template <typename T>
BasicLearner<T>::BasicLearner(const LearnerConfig& config)
    : config_(validated<T>(config)),
      rng_(config.seed),
      // Under SALE the plain critics are not used: the smallest there is.
      critics_(config.num_critics, config.obs_dim, config.act_dim, sale_config(config) ? std::vector<int>{} : config.hidden),
      actor_optimizer_(actor_param_count(config), adam_config(config, config.actor_lr)),
      log_alpha_(VectorT<T>::Constant(1, static_cast<T>(config.initial_log_alpha))),
      d_log_alpha_(VectorT<T>::Zero(1)),
      alpha_optimizer_(1, adam_config(config, config.alpha_lr)) {
  if (sale_config(config_)) {
    sale_ = std::make_unique<SaleModel<T>>(sale_sizes(config_), config_.num_critics, gaussian(), config_.actor_target);
    sale_->initialize(rng_);
    auto add_optimizers = [](std::vector<Adam<T>>& to, const SaleParts<T>& net, const AdamConfig& adam) {
      for (int p = 0; p < net.num_parts(); ++p) to.emplace_back(net.part(p).parameters().size(), adam);
    };
    add_optimizers(sale_encoder_optimizers_, sale_->encoder(), adam_config(config_, config_.encoder_lr));
    for (int i = 0; i < config_.num_critics; ++i) {
      add_optimizers(sale_critic_optimizers_, sale_->critic(i), adam_config(config_, config_.critic_lr));
    }
    add_optimizers(sale_actor_optimizers_, sale_->actor(), adam_config(config_, config_.actor_lr));
  } else {
    critics_.initialize(rng_);
    for (int i = 0; i < config_.num_critics; ++i) {
      critic_optimizers_.emplace_back(critics_.critic(i).parameters().size(), adam_config(config_, config_.critic_lr));
    }
    if (gaussian()) {
      gaussian_.emplace(config_.obs_dim, config_.act_dim, config_.hidden, static_cast<T>(config_.log_std_min),
                        static_cast<T>(config_.log_std_max));
      gaussian_->network().initialize(rng_);
      if (config_.actor_target) gaussian_target_ = gaussian_;
    } else {
      deterministic_.emplace(config_.obs_dim, config_.act_dim, config_.hidden);
      deterministic_->network().initialize(rng_);
      if (config_.actor_target) deterministic_target_ = deterministic_;
    }
  }
  set_network_precision();
  // The learner runs its own threads (config.threads), each with
  // single-threaded products: at these sizes OpenBLAS's threads are no
  // faster, and its threaded driver allocates on every call.
  set_blas_threads(1);
  team_ = std::make_unique<ForkJoin>(config_.threads);
  gradient_steps_ = make_gradient_steps<T>(config_, *team_);
  auto make_slice = [this]() {
    LearnerSlice<T> s;
    if (sale_) {
      s.sale = sale_->make_work();
    } else {
      s.critics = critics_.make_workspace();
      s.actor_gradients = VectorT<T>::Zero(actor_network().parameters().size());
    }
    return s;
  };
  for (int i = 0; i < config_.threads; ++i) slices_.push_back(make_slice());
  probe_ = make_slice();
}

template <typename T>
void BasicLearner<T>::require_plain_networks(const char* where) const {
  if (sale_) {
    throw std::logic_error(std::string("Learner::") + where +
                           ": under representation sale the networks are sale_model()'s");
  }
}

template <typename T>
CriticEnsemble<T>& BasicLearner<T>::critics() {
  require_plain_networks("critics");
  return critics_;
}

template <typename T>
const CriticEnsemble<T>& BasicLearner<T>::critics() const {
  require_plain_networks("critics");
  return critics_;
}

template <typename T>
AdamConfig BasicLearner<T>::adam_config(const LearnerConfig& c, double learning_rate) {
  AdamConfig a;
  a.learning_rate = learning_rate;
  a.beta1 = c.adam_beta1;
  a.beta2 = c.adam_beta2;
  a.epsilon = c.adam_epsilon;
  return a;
}

template <typename T>
T BasicLearner<T>::alpha() const {
  return alpha_of(log_alpha_(0));
}

template <typename T>
T BasicLearner<T>::alpha_of(T log_alpha) const {
  return config_.entropy ? std::exp(log_alpha) : T(0);
}

template <typename T>
int BasicLearner<T>::policy_critic_count() const {
  return config_.policy_critics == PolicyCritics::kFirst ? 1 : config_.num_critics;
}

template <typename T>
void BasicLearner<T>::fill_normal(MatrixT<T>& m, Eigen::Index rows, Eigen::Index cols) {
  ensure_shape(m, rows, cols);
  for (Eigen::Index j = 0; j < m.cols(); ++j)
    for (Eigen::Index i = 0; i < m.rows(); ++i) m(i, j) = static_cast<T>(rng_.normal());
}

template <typename T>
void BasicLearner<T>::scatter(const Batch<T>& batch) {
  const Eigen::Index n = batch.size();
  const Eigen::Index parts = static_cast<Eigen::Index>(slices_.size());
  for (Eigen::Index k = 0; k < parts; ++k) {
    LearnerSlice<T>& s = slices_[k];
    const Eigen::Index begin = n * k / parts;
    const Eigen::Index cols = n * (k + 1) / parts - begin;
    s.begin = begin;
    s.batch.obs = batch.obs.middleCols(begin, cols);
    s.batch.action = batch.action.middleCols(begin, cols);
    s.batch.reward = batch.reward.middleCols(begin, cols);
    s.batch.next_obs = batch.next_obs.middleCols(begin, cols);
    s.batch.done = batch.done.middleCols(begin, cols);
    if (gaussian()) {
      s.target_sample.noise = policy_noise_.middleCols(begin, cols);
      if (updates_ % config_.policy_delay == 0) s.policy_sample.noise = actor_noise_.middleCols(begin, cols);
    }
    if (config_.target_noise > 0) s.smoothing_noise = smoothing_noise_.middleCols(begin, cols);
    s.sale.zs_current = false;
  }
}

template <typename T>
void BasicLearner<T>::check_critic_pass() const {
  const T alpha_value = alpha();
  for (const auto& s : slices_) {
    if (!s.y.allFinite()) {
      if (!std::isfinite(alpha_value)) throw DivergenceError("log_alpha", "its temperature is " + non_finite_name(alpha_value));
      if (!s.target_action.allFinite() || !s.target_log_prob.allFinite()) {
        throw DivergenceError(config_.actor_target ? "actor target" : "actor", "its action at s' is not finite");
      }
      for (int i = 0; i < config_.num_critics; ++i) {
        if (!s.target_q.row(i).allFinite()) {
          throw DivergenceError("target critic " + std::to_string(i + 1), "its value at (s', a') is not finite");
        }
      }
      throw DivergenceError("target", "y is not finite");
    }
    if (!std::isfinite(s.critic_loss)) {
      for (int i = 0; i < config_.num_critics; ++i) {
        const T loss = (critic_loss_value(s, i) - s.y).squaredNorm();
        if (!std::isfinite(loss)) {
          throw DivergenceError("critic " + std::to_string(i + 1), "its loss is " + non_finite_name(loss));
        }
      }
      throw DivergenceError("critics", "their loss is " + non_finite_name(s.critic_loss));
    }
  }
}

template <typename T>
const MatrixT<T>& BasicLearner<T>::critic_loss_value(const LearnerSlice<T>& s, int k) const {
  return sale_ ? sale_->critic_value(s.sale, k) : s.critics.loss_tapes[k].output();
}

template <typename T>
void BasicLearner<T>::check_encoder_pass() const {
  for (const auto& s : slices_) {
    if (!std::isfinite(s.sale.encoder_loss)) {
      throw DivergenceError("encoder", "its loss is " + non_finite_name(s.sale.encoder_loss));
    }
  }
}

template <typename T>
void BasicLearner<T>::check_actor_pass() const {
  for (const auto& s : slices_) {
    if (std::isfinite(s.actor_loss)) continue;
    // The critics' values of the policy's actions, then the actor itself.
    for (Eigen::Index i = 0; i < s.policy_q.rows(); ++i) {
      if (!s.policy_q.row(i).allFinite()) {
        throw DivergenceError("critic " + std::to_string(i + 1), "its value at (s, pi(s)) is not finite");
      }
    }
    throw DivergenceError("actor", "its loss is " + non_finite_name(s.actor_loss));
  }
}

template <typename T>
void BasicLearner<T>::set_network_precision() {
  const Precision p = config_.precision;
  for (const auto& listed : network_list()) {
    Mlp<T>& net = *listed.network;
    net.set_precision(p, listed.forward_only);
    if (p != Precision::kBf16) continue;
    // The products bf16 keeps in fp32 (config.bf16_fp32_*): the critics'
    // input-gradient pass is the trained critics' pass into the actor's loss.
    std::vector<bool> keep(static_cast<size_t>(net.num_layers()), false);
    keep.front() = listed.reads_inputs && config_.bf16_fp32_first_layer;
    if (listed.critic_output) keep.back() = keep.back() || config_.bf16_fp32_critic_output;
    net.keep_fp32(keep, listed.critic && listed.optimizer != nullptr && config_.bf16_fp32_actor_gradient);
  }
}

template <typename T>
void BasicLearner<T>::compute_target(const Batch<T>& batch, const MatrixT<T>& policy_noise,
                                     const MatrixT<T>& smoothing_noise, RowVectorT<T>& y) {
  probe_.batch = batch;
  probe_.sale.zs_current = false;
  if (gaussian()) probe_.target_sample.noise = policy_noise;
  probe_.smoothing_noise = smoothing_noise;
  slice_target(probe_);
  y = probe_.y;
}

template <typename T>
T BasicLearner<T>::critic_loss_and_gradients(const Batch<T>& batch, const RowVectorT<T>& y) {
  probe_.batch = batch;
  probe_.sale.zs_current = false;
  probe_.y = y;
  slice_critic_loss(probe_, T(1) / T(batch.size()));
  if (!sale_) {
    for (int i = 0; i < critics_.size(); ++i) critics_.critic(i).gradients() = probe_.critics.gradients[i];
  }
  return probe_.critic_loss;
}

template <typename T>
T BasicLearner<T>::actor_loss_and_gradients(const MatrixT<T>& obs, const MatrixT<T>& noise) {
  probe_.batch.obs = obs;
  probe_.sale.zs_current = false;
  if (gaussian()) probe_.policy_sample.noise = noise;
  slice_actor_loss(probe_, T(1) / T(obs.cols()));
  if (!sale_) actor_network().gradients() = probe_.actor_gradients;
  return probe_.actor_loss;
}

template <typename T>
void BasicLearner<T>::act(const T* obs, T* action, bool deterministic) {
  const int n_obs = config_.obs_dim;
  const int n_act = config_.act_dim;
  if (sale_) {
    // zs of the fixed encoder, as TD7 acts, then the actor's kind.
    ensure_shape(act_obs_, n_obs, 1);
    std::memcpy(act_obs_.data(), obs, sizeof(T) * n_obs);
    const MatrixT<T>& zs = sale_->fixed_encoder().zs(act_obs_, act_zs_);
    const MatrixT<T>& out = sale_->actor().forward_output(act_obs_, zs, act_sale_);
    if (!gaussian() || deterministic) {
      act_out_ = out.topRows(n_act).array().tanh().matrix();
    } else {
      fill_normal(act_sample_.noise, n_act, 1);
      squashed_gaussian_sample(out, n_act, static_cast<T>(config_.log_std_min), static_cast<T>(config_.log_std_max),
                               act_sample_);
      act_out_ = act_sample_.action;
    }
  } else if (gaussian()) {
    ensure_shape(act_sample_.tape.input(), n_obs, 1);
    std::memcpy(act_sample_.tape.input().data(), obs, sizeof(T) * n_obs);
    if (deterministic) {
      gaussian_->deterministic(act_sample_.tape, act_out_);
    } else {
      fill_normal(act_sample_.noise, n_act, 1);
      gaussian_->sample(act_sample_);
      act_out_ = act_sample_.action;
    }
  } else {
    ensure_shape(act_tape_.input(), n_obs, 1);
    std::memcpy(act_tape_.input().data(), obs, sizeof(T) * n_obs);
    deterministic_->forward(act_tape_, act_out_);
  }
  // A deterministic actor (plain or SALE's) explores with mu + N(0, sigma^2), clipped.
  if (!gaussian() && !deterministic) {
    const T sigma = static_cast<T>(config_.exploration_noise);
    for (int k = 0; k < n_act; ++k) {
      act_out_(k, 0) = std::min(T(1), std::max(T(-1), act_out_(k, 0) + sigma * static_cast<T>(rng_.normal())));
    }
  }
  std::memcpy(action, act_out_.data(), sizeof(T) * n_act);
}

template <typename T>
Mlp<T>& BasicLearner<T>::actor_network() {
  require_plain_networks("actor_network");
  return gaussian() ? gaussian_->network() : deterministic_->network();
}

template <typename T>
const Mlp<T>& BasicLearner<T>::actor_network() const {
  require_plain_networks("actor_network");
  return gaussian() ? gaussian_->network() : deterministic_->network();
}

template <typename T>
Mlp<T>* BasicLearner<T>::actor_target_network() {
  if (gaussian_target_) return &gaussian_target_->network();
  if (deterministic_target_) return &deterministic_target_->network();
  return nullptr;
}

template <typename T>
const Mlp<T>* BasicLearner<T>::actor_target_network() const {
  if (gaussian_target_) return &gaussian_target_->network();
  if (deterministic_target_) return &deterministic_target_->network();
  return nullptr;
}

template <typename T>
Policy BasicLearner<T>::policy_snapshot() const {
  auto as_float = [](const Mlp<T>& from) {
    Mlp<float> net(from.sizes(), from.activation());
    net.set_parameters(from.parameters().template cast<float>());
    return net;
  };
  if (sale_) {
    // The fixed encoder's f, which the actor reads at training (TD7's).
    return Policy(as_float(sale_->fixed_encoder().f()), as_float(sale_->actor().head()),
                  as_float(sale_->actor().body()), config_.actor_kind, config_.act_dim);
  }
  Mlp<float> net(actor_network().sizes());
  net.set_parameters(actor_network().parameters().template cast<float>());
  return Policy(net, config_.actor_kind, config_.act_dim);
}

template <typename T>
template <typename List, typename Self>
List BasicLearner<T>::list_networks(Self& self) {
  List list;
  const int n = self.config_.num_critics;
  if (self.sale_) {
    // Each SALE network part by part. A network's head (part 0) reads s or
    // (s, a), and an encoder's parts read s or (zs, a); the bodies read
    // [h; embeddings]. A critic's body ends in its value. The fixed encoder
    // is never stepped, but the actor's gradient passes through its g.
    enum class Kind { kCritic, kActor, kEncoder };
    auto add = [&list](const std::string& name, auto& net, auto* optimizers, Kind kind, bool forward_only) {
      for (int p = 0; p < net.num_parts(); ++p) {
        const bool critic = kind == Kind::kCritic;
        list.push_back({name + " " + net.part_name(p), &net.part(p), optimizers ? optimizers + p : nullptr, critic,
                        forward_only || (kind == Kind::kEncoder && optimizers == nullptr && p == SaleEncoder<T>::kF),
                        p == 0 || kind == Kind::kEncoder, critic && p == SaleCritic<T>::kBody});
      }
    };
    auto& sale = *self.sale_;
    using AdamPointer = decltype(&self.sale_actor_optimizers_[0]);
    const AdamPointer none = nullptr;
    for (int i = 0; i < n; ++i) {
      add("critic " + std::to_string(i + 1), sale.critic(i), &self.sale_critic_optimizers_[2 * i], Kind::kCritic, false);
    }
    for (int i = 0; i < n; ++i) add("target critic " + std::to_string(i + 1), sale.critic_target(i), none, Kind::kCritic, true);
    add("actor", sale.actor(), &self.sale_actor_optimizers_[0], Kind::kActor, false);
    if (auto* target = sale.actor_target()) add("actor target", *target, none, Kind::kActor, true);
    add("encoder", sale.encoder(), &self.sale_encoder_optimizers_[0], Kind::kEncoder, false);
    add("fixed encoder", sale.fixed_encoder(), none, Kind::kEncoder, false);
    add("fixed target encoder", sale.fixed_target_encoder(), none, Kind::kEncoder, true);
    return list;
  }
  for (int i = 0; i < n; ++i) {
    list.push_back({"critic " + std::to_string(i + 1), &self.critics_.critic(i), &self.critic_optimizers_[i], true,
                    false, true, true});
  }
  for (int i = 0; i < n; ++i) {
    list.push_back({"target critic " + std::to_string(i + 1), &self.critics_.target(i), nullptr, true, true, true, true});
  }
  list.push_back({"actor", &self.actor_network(), &self.actor_optimizer_, false, false, true, false});
  if (auto* target = self.actor_target_network()) {
    list.push_back({"actor target", target, nullptr, false, true, true, false});
  }
  return list;
}

template <typename T>
typename BasicLearner<T>::NetworkList BasicLearner<T>::network_list() {
  return list_networks<NetworkList>(*this);
}

template <typename T>
typename BasicLearner<T>::ConstNetworkList BasicLearner<T>::network_list() const {
  return list_networks<ConstNetworkList>(*this);
}

template <typename T>
std::vector<const Mlp<T>*> BasicLearner<T>::networks() const {
  std::vector<const Mlp<T>*> nets;
  for (const auto& listed : network_list()) nets.push_back(listed.network);
  return nets;
}

template <typename T>
std::vector<std::string> BasicLearner<T>::network_names() const {
  std::vector<std::string> names;
  for (const auto& listed : network_list()) names.push_back(listed.name);
  return names;
}

template <typename T>
std::string BasicLearner<T>::non_finite_part() const {
  auto finite = [](const VectorT<T>& v) { return v.allFinite(); };
  auto finite_moments = [&finite](const Adam<T>& a) { return finite(a.first_moment()) && finite(a.second_moment()); };
  // Every network's parameters, then every optimiser (the state's order).
  const ConstNetworkList list = network_list();
  for (const auto& listed : list) {
    if (!finite(listed.network->parameters())) return listed.name;
  }
  for (const auto& listed : list) {
    if (listed.optimizer != nullptr && !finite_moments(*listed.optimizer)) return listed.name + " optimiser";
  }
  if (!std::isfinite(log_alpha_(0)) || !std::isfinite(alpha()) || !finite_moments(alpha_optimizer_)) {
    return "log_alpha";
  }
  return "";
}

template class BasicLearner<float>;
template class BasicLearner<double>;

}  // namespace opac
