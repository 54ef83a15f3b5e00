// The learner's state as bytes and back (the format: learner_state.hpp).
// Loading reads and checks everything into a LearnerState of this learner's
// shapes before it changes anything, then moves it in: no other learner is
// built.
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "opac/io/random_bytes.hpp"
#include "opac/io/byte_stream.hpp"
#include "opac/learner/learner.hpp"
#include "opac/util/printable.hpp"

namespace opac {
namespace {

constexpr char kMagic[8] = {'O', 'P', 'A', 'C', 'L', 'R', 'N', '3'};
// Format 2, before the representation: read as representation none.
constexpr char kMagicV2[8] = {'O', 'P', 'A', 'C', 'L', 'R', 'N', '2'};
// Format 1, before the precision byte: read as fp32.
constexpr char kMagicV1[8] = {'O', 'P', 'A', 'C', 'L', 'R', 'N', '1'};

}  // namespace

template <typename T>
void BasicLearner<T>::save(ByteWriter& out) const {
  out.put_bytes(kMagic, sizeof(kMagic));
  out.put<uint32_t>(sizeof(T));
  out.put<uint8_t>(static_cast<uint8_t>(config_.precision));
  out.put_string(config_.preset);
  out.put<int32_t>(config_.obs_dim);
  out.put<int32_t>(config_.act_dim);
  out.put_array(config_.hidden.data(), config_.hidden.size());
  out.put<int32_t>(config_.num_critics);
  out.put<uint8_t>(static_cast<uint8_t>(config_.actor_kind));
  out.put<uint8_t>(config_.actor_target ? 1 : 0);
  out.put<uint8_t>(static_cast<uint8_t>(config_.representation));
  if (sale_) {
    out.put<int32_t>(config_.sale_zs_dim);
    out.put<int32_t>(config_.sale_hidden);
  }
  const ConstNetworkList list = network_list();
  for (const auto& listed : list) listed.network->save(out);
  for (const auto& listed : list) {
    if (listed.optimizer != nullptr) listed.optimizer->save(out);
  }
  out.put(log_alpha_(0));
  alpha_optimizer_.save(out);
  out.put(updates_);
  out.put(last_actor_loss_);
  out.put(last_mean_log_prob_);
  write_random(out, rng_);
  // Only under target_clip, so that every other learner's bytes are as before.
  if (config_.target_clip) {
    for (double x : {clip_.lo, clip_.hi, clip_.seen_lo, clip_.seen_hi}) out.put<double>(x);
  }
}

template <typename T>
LearnerState<T> BasicLearner<T>::read_state(ByteReader& in) const {
  // The header: format, scalar, precision, and the layout, which must be
  // this learner's.
  char magic[sizeof(kMagic)];
  in.get_bytes(magic, sizeof(magic));
  const bool v3 = std::memcmp(magic, kMagic, sizeof(kMagic)) == 0;
  const bool v2 = v3 || std::memcmp(magic, kMagicV2, sizeof(kMagicV2)) == 0;
  if (!v2 && std::memcmp(magic, kMagicV1, sizeof(kMagicV1)) != 0) {
    throw std::runtime_error("not a learner state (bad magic)");
  }
  const auto scalar = in.get<uint32_t>();
  if (scalar != sizeof(T)) throw std::runtime_error("learner state was saved with another scalar type");
  LearnerState<T> state;
  state.precision = Precision::kFp32;
  if (v2) {
    const auto p = in.get<uint8_t>();
    if (p > static_cast<uint8_t>(Precision::kBf16)) {
      throw std::runtime_error("learner state has an unknown precision code " + std::to_string(p));
    }
    state.precision = static_cast<Precision>(p);
  }
  const std::string preset = in.get_string(kMaxNameBytes);
  if (preset != config_.preset) {
    throw std::runtime_error("learner state is of preset " + printable(preset) + ", this learner is " + config_.preset);
  }
  const auto obs_dim = in.get<int32_t>();
  const auto act_dim = in.get<int32_t>();
  if (obs_dim != config_.obs_dim || act_dim != config_.act_dim) {
    throw std::runtime_error("learner state has obs_dim " + std::to_string(obs_dim) + " and act_dim " +
                             std::to_string(act_dim) + ", this learner " + std::to_string(config_.obs_dim) + " and " +
                             std::to_string(config_.act_dim));
  }
  const uint64_t layers = in.get<uint64_t>();
  if (layers > static_cast<uint64_t>(in.remaining()) / sizeof(int)) {
    throw std::runtime_error("learner state has " + std::to_string(layers) + " hidden layers, more than it holds");
  }
  std::vector<int> hidden(layers);
  in.get_bytes(hidden.data(), sizeof(int) * layers);
  const auto num_critics = in.get<int32_t>();
  const auto actor_kind = in.get<uint8_t>();
  const auto actor_target = in.get<uint8_t>();
  // The representation (format 3; none before) first: another one differs
  // in every network.
  const auto representation = v3 ? in.get<uint8_t>() : static_cast<uint8_t>(Representation::kNone);
  auto representation_name = [](uint8_t r) {
    return r == static_cast<uint8_t>(Representation::kNone)   ? std::string("none")
           : r == static_cast<uint8_t>(Representation::kSale) ? std::string("sale")
                                                               : "unknown (" + std::to_string(r) + ")";
  };
  if (representation != static_cast<uint8_t>(config_.representation)) {
    throw std::runtime_error("learner state has representation " + representation_name(representation) +
                             ", this learner " + representation_name(static_cast<uint8_t>(config_.representation)));
  }
  if (sale_) {
    const auto zs_dim = in.get<int32_t>();
    const auto sale_hidden = in.get<int32_t>();
    if (zs_dim != config_.sale_zs_dim || sale_hidden != config_.sale_hidden) {
      throw std::runtime_error("learner state has SALE's sale_zs_dim " + std::to_string(zs_dim) + " and sale_hidden " +
                               std::to_string(sale_hidden) + ", this learner " + std::to_string(config_.sale_zs_dim) +
                               " and " + std::to_string(config_.sale_hidden));
    }
  }
  if (hidden != config_.hidden) {
    auto sizes = [](const std::vector<int>& h) {
      std::string out;
      for (int x : h) out += (out.empty() ? "" : ",") + std::to_string(x);
      return out;
    };
    if (layers != config_.hidden.size()) {
      throw std::runtime_error("learner state has " + std::to_string(layers) + " hidden layers, this learner " +
                               std::to_string(config_.hidden.size()));
    }
    throw std::runtime_error("learner state has hidden layers " + sizes(hidden) + ", this learner " +
                             sizes(config_.hidden) + " (train on with the state's: hidden=" + sizes(hidden) + ")");
  }
  if (num_critics != config_.num_critics || actor_kind != static_cast<uint8_t>(config_.actor_kind) ||
      actor_target != (config_.actor_target ? 1 : 0)) {
    throw std::runtime_error("learner state has another critic count or actor layout");
  }

  // The body, as save() wrote it, into networks of this learner's layer
  // sizes and optimisers of their parameter counts and settings.
  auto read_adam = [&in](const Adam<T>& like, const std::string& name) {
    Adam<T> adam(like.first_moment().size(), like.config());
    adam.load(in, name);
    return adam;
  };
  const ConstNetworkList list = network_list();
  for (const auto& listed : list) {
    Mlp<T> net(listed.network->sizes(), listed.network->activation());
    net.load(in, listed.name);
    state.networks.push_back({net.parameters(), std::nullopt});
  }
  for (size_t k = 0; k < list.size(); ++k) {
    if (list[k].optimizer != nullptr) state.networks[k].optimizer = read_adam(*list[k].optimizer, list[k].name);
  }
  state.log_alpha = in.get<T>();
  state.alpha_optimizer = read_adam(alpha_optimizer_, "log_alpha");
  state.updates = in.get<int64_t>();
  state.last_actor_loss = in.get<T>();
  state.last_mean_log_prob = in.get<T>();
  read_random(in, state.rng);
  if (state.updates < 0) throw std::runtime_error("learner state has a negative update count");
  if (!std::isfinite(state.log_alpha) || !std::isfinite(alpha_of(state.log_alpha))) {
    throw std::runtime_error("learner state has a log_alpha whose temperature is not finite");
  }
  if (!std::isfinite(state.last_actor_loss) || !std::isfinite(state.last_mean_log_prob)) {
    throw std::runtime_error("learner state has a non-finite last actor loss or log-probability");
  }
  if (config_.target_clip) {
    TargetClipRange& c = state.clip;
    c.lo = in.get<double>();
    c.hi = in.get<double>();
    c.seen_lo = in.get<double>();
    c.seen_hi = in.get<double>();
    // The clip a finite interval; the targets seen one too, or none yet (+inf, -inf).
    const bool none_seen = c.seen_lo == std::numeric_limits<double>::infinity() &&
                           c.seen_hi == -std::numeric_limits<double>::infinity();
    if (!std::isfinite(c.lo) || !std::isfinite(c.hi) || c.lo > c.hi ||
        (!none_seen && (!std::isfinite(c.seen_lo) || !std::isfinite(c.seen_hi) || c.seen_lo > c.seen_hi))) {
      throw std::runtime_error("learner state has an invalid target clip range");
    }
  }
  return state;
}

template <typename T>
LearnerState<T> BasicLearner<T>::read_state(const std::vector<uint8_t>& bytes) const {
  ByteReader in(bytes);
  LearnerState<T> state = read_state(in);
  if (in.remaining() != 0) throw std::runtime_error("learner state has trailing bytes");
  return state;
}

template <typename T>
void BasicLearner<T>::adopt_state(LearnerState<T>&& state) {
  const NetworkList list = network_list();
  // A state read by another learner may not fit; refuse it whole.
  auto fits_network = [](const typename LearnerState<T>::Network& part, const Mlp<T>& net, const Adam<T>* optimizer) {
    if (part.parameters.size() != net.parameters().size() || part.optimizer.has_value() != (optimizer != nullptr)) {
      return false;
    }
    return optimizer == nullptr || part.optimizer->first_moment().size() == optimizer->first_moment().size();
  };
  bool fits = state.networks.size() == list.size() && state.alpha_optimizer.has_value();
  for (size_t k = 0; fits && k < list.size(); ++k) {
    fits = fits_network(state.networks[k], *list[k].network, list[k].optimizer);
  }
  if (!fits) throw std::invalid_argument("adopt_state: the state does not fit this learner's networks");

  for (size_t k = 0; k < list.size(); ++k) {
    list[k].network->set_parameters(std::move(state.networks[k].parameters));
    if (list[k].optimizer != nullptr) *list[k].optimizer = std::move(*state.networks[k].optimizer);
  }
  alpha_optimizer_ = std::move(*state.alpha_optimizer);
  log_alpha_(0) = state.log_alpha;
  updates_ = state.updates;
  last_actor_loss_ = state.last_actor_loss;
  last_mean_log_prob_ = state.last_mean_log_prob;
  rng_ = state.rng;
  clip_ = state.clip;
  load_note_.clear();
  if (state.precision != config_.precision) {
    load_note_ = "the learner state was trained in " + to_string(state.precision) + " and continues in " +
                 to_string(config_.precision) +
                 " (its float weights, Adam moments and counters load as they are; only the rounding of "
                 "the products changes)";
  }
}

template <typename T>
void BasicLearner<T>::load(ByteReader& in) {
  adopt_state(read_state(in));
}

template <typename T>
std::vector<uint8_t> BasicLearner<T>::save_state() const {
  ByteWriter out;
  save(out);
  return out.take();
}

template <typename T>
void BasicLearner<T>::load_state(const std::vector<uint8_t>& bytes) {
  adopt_state(read_state(bytes));
}

// The members defined here (learner.cpp instantiates the rest of the class).
template void BasicLearner<float>::save(ByteWriter&) const;
template void BasicLearner<double>::save(ByteWriter&) const;
template LearnerState<float> BasicLearner<float>::read_state(const std::vector<uint8_t>&) const;
template LearnerState<double> BasicLearner<double>::read_state(const std::vector<uint8_t>&) const;
template void BasicLearner<float>::adopt_state(LearnerState<float>&&);
template void BasicLearner<double>::adopt_state(LearnerState<double>&&);
template void BasicLearner<float>::load(ByteReader&);
template void BasicLearner<double>::load(ByteReader&);
template std::vector<uint8_t> BasicLearner<float>::save_state() const;
template std::vector<uint8_t> BasicLearner<double>::save_state() const;
template void BasicLearner<float>::load_state(const std::vector<uint8_t>&);
template void BasicLearner<double>::load_state(const std::vector<uint8_t>&);

}  // namespace opac
