// What only tests need of the learner and its critics, kept out of the
// product: built from the public API where it can be, and through
// LearnerProbe, the learner's one friend for tests, where a test looks at
// what a part-function computed on the way.
#pragma once

#include <string>
#include <utility>

#include "opac/learner/critic_ensemble.hpp"
#include "opac/learner/learner.hpp"
#include "opac/learner/learner_config.hpp"

namespace opac {

// The target rule of a name as the learner's target_rule setting reads it;
// throws std::invalid_argument quoting the name if it is none.
inline TargetRule target_rule_from_string(const std::string& name) {
  LearnerConfig config;
  config.set("target_rule", name);
  return config.target_rule;
}

// Sets a learner's log_alpha, everything else as it was: through its state,
// which adopt_state takes as it is (a NaN too).
template <typename T>
void set_log_alpha(BasicLearner<T>& learner, double value) {
  LearnerState<T> state = learner.read_state(learner.save_state());
  state.log_alpha = static_cast<T>(value);
  learner.adopt_state(std::move(state));
}

// The critics' passes on a workspace of their own, as one caller of the
// whole batch: the loss fills every critic's gradients() with the gradient
// of sum_i mean_b (Q_i - y)^2, and add_action_gradient back-propagates the
// last evaluate_for_policy.
template <typename T>
class CriticPasses {
 public:
  explicit CriticPasses(CriticEnsemble<T>& critics) : critics_(critics), workspace_(critics.make_workspace()) {}

  T loss_and_gradients(const MatrixT<T>& obs, const MatrixT<T>& act, const RowVectorT<T>& y) {
    const T loss = critics_.loss_and_gradients(workspace_, obs, act, y, T(1) / T(obs.cols()));
    for (int i = 0; i < critics_.size(); ++i) critics_.critic(i).gradients() = workspace_.gradients[i];
    return loss;
  }
  void evaluate_for_policy(int count, const MatrixT<T>& obs, const MatrixT<T>& act, MatrixT<T>& q) {
    critics_.evaluate_for_policy(workspace_, count, obs, act, q);
  }
  void add_action_gradient(int i, const RowVectorT<T>& d_q, MatrixT<T>& d_action) {
    critics_.add_action_gradient(workspace_, i, d_q, d_action);
  }

 private:
  CriticEnsemble<T>& critics_;
  CriticWorkspace<T> workspace_;
};

// What the learner's part-functions on a whole batch leave in its work space.
template <typename T>
struct LearnerProbe {
  // a' of the last compute_target.
  static const MatrixT<T>& target_actions(const BasicLearner<T>& learner) { return learner.probe_.target_action; }
  // log pi of the samples of the last actor_loss_and_gradients (zeros for
  // the deterministic actor).
  static const RowVectorT<T>& last_log_prob(const BasicLearner<T>& learner) { return learner.probe_.log_prob; }
  // Under SALE, the passes and gradients of the last part-function on a
  // whole batch (critic_loss_and_gradients, actor_loss_and_gradients).
  static const SaleWork<T>& sale_work(const BasicLearner<T>& learner) { return learner.probe_.sale; }
};

}  // namespace opac
