#include "opac/training/policy_checkpoints.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace opac {

PolicyCheckpointRule::PolicyCheckpointRule(const LearnerConfig& config)
    : late_episodes_(config.policy_checkpoint_episodes),
      late_updates_(config.policy_checkpoint_late_updates),
      decay_(config.policy_checkpoint_decay) {}

PolicyCheckpointRule::Outcome PolicyCheckpointRule::episode_end(int64_t length, double episode_return) {
  State& s = state_;
  s.lowest_return = s.episodes_judged == 0 ? episode_return : std::min(s.lowest_return, episode_return);
  ++s.episodes_judged;
  s.steps_owed += length;
  if (s.has_kept && s.lowest_return < s.kept_score) return batch(false);
  if (s.episodes_judged >= s.episodes_to_judge) {
    s.has_kept = true;
    s.kept_score = s.lowest_return;
    return batch(true);
  }
  return {};
}

PolicyCheckpointRule::Outcome PolicyCheckpointRule::batch(bool keep) {
  Outcome out{keep, state_.steps_owed};
  state_.episodes_judged = 0;
  state_.steps_owed = 0;
  return out;
}

void PolicyCheckpointRule::before_update(int64_t updates_made) {
  if (updates_made != late_updates_) return;
  state_.kept_score *= decay_;
  state_.episodes_to_judge = late_episodes_;
}

void PolicyCheckpointRule::set_state(const State& s) {
  auto refuse = [](const std::string& what) {
    throw std::invalid_argument("the policy checkpoints' state is invalid: " + what);
  };
  if (s.episodes_judged < 0 || s.steps_owed < 0) refuse("a negative counter");
  if (s.episodes_to_judge != 1 && s.episodes_to_judge != late_episodes_) {
    refuse("it judges a policy on " + std::to_string(s.episodes_to_judge) + " episodes, this rule on 1 or " +
           std::to_string(late_episodes_));
  }
  if (s.episodes_judged >= s.episodes_to_judge) refuse("a judgement that should have ended");
  if (s.steps_owed < s.episodes_judged) refuse("fewer steps owed than episodes judged");
  if (!std::isfinite(s.lowest_return) || !std::isfinite(s.kept_score)) refuse("a score is not finite");
  state_ = s;
}

}  // namespace opac
