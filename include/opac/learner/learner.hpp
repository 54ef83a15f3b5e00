// The learner: OPAC (Algorithm 1 of the paper) and its two baselines, SAC and
// TD3, as presets of one update rule (see LearnerConfig and docs/design.md).
//
// update() (src/learner/update_rule.cpp) reads top to bottom like Algorithm 1,
// numbered as in docs/algorithm.md (line 1, the batch, is the caller's):
//   2. target action a' and log pi'(a'|s') from the target policy (with
//      target smoothing noise where configured),
//   3. combined target value of the target critics by the preset's rule,
//   4. y = r + gamma (1 - d) (combined - alpha log pi'),
//   5. one Adam step on every critic for sum_i mean (Q_i(s,a) - y)^2,
//   6. every policy_delay-th step: the actor step, the temperature step and
//      Polyak averaging of every target network.
//
// Under representation sale (TD7's SALE: sale_model.hpp) a line 0 comes
// first, the encoder's loss and step, and lines 2-6 run SALE's critics and
// actor, which read the embeddings of the encoder's two fixed copies; the
// copies move on every target_refresh_interval updates.
//
// Open point of the paper, settled here: the entropy term of the target is
// the log-probability of the target policy's own sample u ~ pi'(.|s'), taken
// before the smoothing noise is added to tanh(u).
//
// Threads: with config.threads = n the batch is cut into n column slices
// that run every pass at once; gradients are summed before each Adam step.
// Runs are bit-reproducible for a seed and a thread count (the summation
// order of the gradients depends on the count). Constructing a learner sets
// OpenBLAS (process-wide) to one thread per caller.
//
// Precision (config.precision): fp32 runs every product in OpenBLAS; bf16
// runs the products of every network pass with bf16 inputs and float
// accumulation (float learner only, on a CPU with AVX512-BF16, refused at
// construction otherwise). Each network refreshes its bf16 weight copies
// itself, once per change of its parameters (an optimiser step, a Polyak
// update, a load). The state records its precision; loading a state of the
// other precision is allowed, and load_note() then says so.
//
// Templated on the scalar so the gradient code can be checked against finite
// differences in double; training uses BasicLearner<float> (= Learner).
#pragma once

#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "opac/nn/adam.hpp"
#include "opac/learner/actors.hpp"
#include "opac/learner/critic_ensemble.hpp"
#include "opac/learner/gradient_steps.hpp"
#include "opac/learner/learner_config.hpp"
#include "opac/learner/learner_state.hpp"
#include "opac/learner/policy.hpp"
#include "opac/learner/replay_buffer.hpp"
#include "opac/learner/sale_model.hpp"
#include "opac/util/fork_join.hpp"
#include "opac/util/random.hpp"

namespace opac {

class ByteWriter;
class ByteReader;

// Thrown by update() when a value of the step is NaN or infinite (a target,
// a loss, a gradient, the temperature): network() names where it arose
// ("critic 2", "target critic 1", "actor", "actor target", "log_alpha",
// "critics" or "target"), what() is "<network>: <what happened>". The step
// that would have applied it is not taken, so the networks stay finite;
// the learner is then mid-update and only fit to be looked at or reloaded.
class DivergenceError : public std::runtime_error {
 public:
  DivergenceError(const std::string& network, const std::string& what)
      : std::runtime_error(network + ": " + what), network_(network) {}
  const std::string& network() const { return network_; }

 private:
  std::string network_;
};

template <typename T>
struct UpdateStats {
  T critic_loss = 0;
  T encoder_loss = 0;     // SALE's encoder loss (0 without SALE)
  T actor_loss = 0;       // last actor loss (updated every policy_delay steps)
  T alpha = 0;            // temperature used in this step
  T mean_target = 0;      // mean of y over the batch
  T mean_log_prob = 0;    // mean log pi(a~|s) of the last actor step
  bool policy_updated = false;
  // The update ended a target_refresh_interval: hard targets were copied,
  // the target clip took its new range (and LAP's highest priority is due
  // for its reset: the trainer's buffer does it).
  bool refreshed = false;
};


// Work space for one column slice of a batch: its share of the batch, the
// activations of every pass over it, and its gradients.
template <typename T>
struct LearnerSlice {
  Eigen::Index begin = 0;
  Batch<T> batch;
  MatrixT<T> smoothing_noise;  // policy and actor noise live in the samples
  CriticWorkspace<T> critics;
  GaussianSample<T> target_sample;  // pi'(.|s')
  GaussianSample<T> policy_sample;  // pi(.|s) for the actor loss
  MlpTape<T> target_tape, policy_tape;
  MatrixT<T> target_action, policy_action, target_q, policy_q, d_action, d_output;
  RowVectorT<T> y, combined, target_log_prob, log_prob, d_q, d_log_prob, td_max;
  VectorT<T> actor_gradients;
  SaleWork<T> sale;  // under representation sale: its passes and gradients
  T critic_loss = 0;
  T actor_loss = 0;
};

template <typename T>
class BasicLearner {
 public:
  // Validates the configuration (throws std::invalid_argument naming the
  // field) and initialises every network from config.seed.
  explicit BasicLearner(const LearnerConfig& config);

  const LearnerConfig& config() const { return config_; }

  // One gradient step on a batch of config.batch_size transitions. Throws
  // DivergenceError, before the step that would apply it, when the step
  // meets a non-finite value.
  UpdateStats<T> update(const Batch<T>& batch);

  // Action in [-1, 1]^act_dim for one observation. Deterministic: tanh(mean)
  // (TD3: mu). Otherwise the exploration action: a sample of pi (OPAC, SAC)
  // or mu + N(0, exploration_noise^2), clipped (TD3).
  void act(const T* obs, T* action, bool deterministic);

  // ---- The parts of update(), public so that tests can check each one. ----
  // y for `batch`; policy_noise and smoothing_noise are standard normal
  // (act_dim x batch) draws for the target policy's sample and for target
  // smoothing.
  void compute_target(const Batch<T>& batch, const MatrixT<T>& policy_noise, const MatrixT<T>& smoothing_noise,
                      RowVectorT<T>& y);
  // Critic loss; fills the critics' gradients().
  T critic_loss_and_gradients(const Batch<T>& batch, const RowVectorT<T>& y);
  // Actor loss on observations `obs` with standard normal draws `noise`
  // (ignored by the deterministic actor); fills the actor network's
  // gradients().
  T actor_loss_and_gradients(const MatrixT<T>& obs, const MatrixT<T>& noise);
  // Temperature loss -log_alpha * mean(log_prob + target_entropy) and its
  // derivative with respect to log_alpha.
  T temperature_loss_and_gradient(const RowVectorT<T>& log_prob, T* d_log_alpha) const;

  T alpha() const;
  T log_alpha() const { return log_alpha_(0); }
  int64_t num_updates() const { return updates_; }
  // Of the last update's batch, max_k |Q_k(s_b, a_b) - y_b| of every
  // transition (LAP's priorities; kept under replay: lap only).
  const RowVectorT<T>& last_td_errors() const { return td_errors_; }
  const TargetClipRange& target_clip_range() const { return clip_; }

  // Without SALE: the critics, and the actor's network (Gaussian or
  // deterministic) and its target, if any. Under SALE they throw
  // std::logic_error: its networks are sale_model()'s.
  CriticEnsemble<T>& critics();
  const CriticEnsemble<T>& critics() const;
  Mlp<T>& actor_network();
  const Mlp<T>& actor_network() const;
  Mlp<T>* actor_target_network();
  const Mlp<T>* actor_target_network() const;
  // Under representation sale its networks, null otherwise.
  SaleModel<T>* sale_model() { return sale_.get(); }
  const SaleModel<T>* sale_model() const { return sale_.get(); }
  // A copy of the current actor for deterministic evaluation.
  Policy policy_snapshot() const;
  // Every network in a fixed order (network_list()'s): critics, target
  // critics, actor, actor target; under SALE each network's parts ("critic
  // 1 head", "critic 1 body", ...), then the encoder's, the fixed encoder's
  // and the fixed target encoder's ("encoder f", "encoder g", ...).
  std::vector<const Mlp<T>*> networks() const;
  // Their names in the same order, as messages give them: "critic 1" ...
  // "critic N", "target critic 1" ..., "actor", "actor target".
  std::vector<std::string> network_names() const;
  // The first part of the state holding a NaN or an infinity: a network's
  // name, "<network> optimiser" (its Adam moments), or "log_alpha" (also for
  // a temperature that overflows); "" if every value is finite.
  std::string non_finite_part() const;

  // The whole learner state (networks, optimiser moments and step counts,
  // log-alpha, update counter, generator) as bytes, and back
  // (learner_state.hpp has the format). load_state refuses, changing
  // nothing, data of another preset or network size.
  std::vector<uint8_t> save_state() const;
  void load_state(const std::vector<uint8_t>& bytes);
  void save(ByteWriter& out) const;
  void load(ByteReader& in);
  // load_state in two halves: read_state reads and checks the state as
  // load_state does, changing nothing (of this learner it reads only the
  // configuration and the networks' layer sizes, which never change);
  // adopt_state applies what read_state gave, and does not fail on it.
  LearnerState<T> read_state(const std::vector<uint8_t>& bytes) const;
  void adopt_state(LearnerState<T>&& state);
  // After a load: empty, or a sentence for people when the state was saved
  // in another precision than this learner runs (the load still happened).
  const std::string& load_note() const { return load_note_; }

  BasicLearner(BasicLearner&&) = default;
  BasicLearner& operator=(BasicLearner&&) = default;

 private:
  // Tests read what the part-functions above leave in probe_ (test/learner_probe.hpp).
  template <typename>
  friend struct LearnerProbe;

  // One of the learner's networks (or a SALE network's part) as
  // network_list() gives it.
  template <typename Net, typename Opt>
  struct ListedNetwork {
    std::string name;  // as messages and the state give it
    Net* network;
    Opt* optimizer;     // its Adam; null for a copy that is never stepped
    bool critic;        // a critic or a critic's target (not the actor or its target), or a part of one
    bool forward_only;  // runs forward passes only (a target; a copy no gradient passes through)
    bool reads_inputs;  // its first layer reads s or a (not a SALE body, which reads [h; embeddings])
    bool critic_output; // its last layer is a critic's value
  };
  using NetworkList = std::vector<ListedNetwork<Mlp<T>, Adam<T>>>;
  using ConstNetworkList = std::vector<ListedNetwork<const Mlp<T>, const Adam<T>>>;
  // The one list of the learner's networks, which networks(), the names,
  // the state's bytes, adopt_state, the non-finite check and the precision
  // settings walk: critics, target critics, actor, actor target (if any).
  NetworkList network_list();
  ConstNetworkList network_list() const;
  // Both of them, written once for a learner of either constness.
  template <typename List, typename Self>
  static List list_networks(Self& self);

  bool gaussian() const { return config_.actor_kind == ActorKind::kGaussian; }
  // Throws std::logic_error under SALE, for the accessors of the networks without it.
  void require_plain_networks(const char* where) const;
  int policy_critic_count() const;
  void fill_normal(MatrixT<T>& m, Eigen::Index rows, Eigen::Index cols);
  // The per-slice passes of one update.
  void slice_encoder_loss(LearnerSlice<T>& s, T scale) const;
  void slice_target(LearnerSlice<T>& s) const;
  void slice_critic_loss(LearnerSlice<T>& s, T scale) const;
  void slice_actor_loss(LearnerSlice<T>& s, T scale) const;
  // Cuts batch and noise into the slices.
  void scatter(const Batch<T>& batch);
  // Throws DivergenceError naming the source of a non-finite target or
  // critic loss in the slices.
  void check_critic_pass() const;
  // The same for a non-finite actor loss: a critic's value of the policy's
  // actions, or the actor.
  void check_actor_pass() const;
  // The same for SALE's encoder loss.
  void check_encoder_pass() const;
  // Critic k's Q(s, a) in the critic loss's pass of slice s.
  const MatrixT<T>& critic_loss_value(const LearnerSlice<T>& s, int k) const;
  void encoder_step();
  void critic_step();
  void actor_step();
  void temperature_step();
  // f(target, network) for every target network and its network, on the team.
  template <typename F>
  void for_each_target(F&& f);
  void update_target_networks();
  // The end of a target_refresh_interval: hard target copies, the clip's range.
  void refresh_targets();
  void set_network_precision();
  // The actor's raw output turned into the action (and log pi) of its kind:
  // a squashed Gaussian's sample into `sample`, or tanh into `action`.
  void action_from_output(const MatrixT<T>& out, GaussianSample<T>& sample, MatrixT<T>& action,
                          RowVectorT<T>& log_prob) const;
  // read_state from a stream that may go on after the state (as load()).
  LearnerState<T> read_state(ByteReader& in) const;
  // The temperature of a log_alpha: exp(log_alpha), 0 without entropy.
  T alpha_of(T log_alpha) const;
  // Adam's settings for a network of this configuration.
  static AdamConfig adam_config(const LearnerConfig& c, double learning_rate);

  LearnerConfig config_;
  Random rng_;
  CriticEnsemble<T> critics_;
  std::optional<GaussianActor<T>> gaussian_;
  std::optional<GaussianActor<T>> gaussian_target_;
  std::optional<DeterministicActor<T>> deterministic_;
  std::optional<DeterministicActor<T>> deterministic_target_;
  std::vector<Adam<T>> critic_optimizers_;
  Adam<T> actor_optimizer_;
  VectorT<T> log_alpha_;
  VectorT<T> d_log_alpha_;
  Adam<T> alpha_optimizer_;
  int64_t updates_ = 0;
  T last_actor_loss_ = 0;
  T last_mean_log_prob_ = 0;
  TargetClipRange clip_;
  RowVectorT<T> td_errors_;
  std::string load_note_;
  // Under representation sale: its networks, and the Adam of every part
  // (the encoder's f and g; critic i's head and body at 2 i and 2 i + 1; the
  // actor's head and body).
  std::unique_ptr<SaleModel<T>> sale_;
  std::vector<Adam<T>> sale_encoder_optimizers_, sale_critic_optimizers_, sale_actor_optimizers_;

  // Threads and work space, shaped on the first update and reused after.
  std::unique_ptr<ForkJoin> team_;
  std::vector<LearnerSlice<T>> slices_;
  // The gradient steps of config.precision, on team_.
  std::unique_ptr<GradientSteps<T>> gradient_steps_;
  LearnerSlice<T> probe_;  // the whole batch, for the public part-functions
  MatrixT<T> policy_noise_, smoothing_noise_, actor_noise_;
  RowVectorT<T> log_prob_;
  GaussianSample<T> act_sample_;
  MlpTape<T> act_tape_;
  MatrixT<T> act_out_;
  MatrixT<T> act_obs_;
  SaleStatePass<T> act_zs_;
  SaleActorPass<T> act_sale_;
};

using Learner = BasicLearner<float>;

}  // namespace opac
