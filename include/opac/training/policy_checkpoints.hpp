// TD7's policy checkpoints (Fujimoto et al. 2023, "For SALE", section 5):
// the rule that decides, at the end of each training episode, whether the
// policy that ran it is kept as the one to evaluate and deploy, and when
// the updates its steps owe are made.
//
// The updates are made in batches at the ends of episodes: as many as the
// steps taken since the last batch. A policy is judged on the training
// episodes it runs between two batches, by the lowest return among them:
//   - an episode whose return is below the kept policy's score ends the
//     judgement at once: the policy is not kept, and the batch is made;
//   - after `episodes` judged episodes none of which fell below it, the
//     policy is kept with the lowest of their returns as its score, and the
//     batch is made.
// `episodes` is 1 until the late update (policy_checkpoint_late_updates),
// and policy_checkpoint_episodes from then on; when late begins (before
// that update) the kept score is multiplied by policy_checkpoint_decay once.
// Before any policy is kept, every score is above the kept one.
//
// The rule holds only counters; the trainer holds the kept policy, makes
// the updates and calls before_update() before each of them.
#pragma once

#include <cstdint>

#include "opac/learner/learner_config.hpp"

namespace opac {

class PolicyCheckpointRule {
 public:
  // What the rule holds, as a checkpoint stores it.
  struct State {
    int64_t episodes_judged = 0;  // of the policy now running
    int64_t steps_owed = 0;       // steps taken since the last batch
    double lowest_return = 0;     // of the episodes judged (read when episodes_judged > 0)
    bool has_kept = false;        // a policy has been kept
    double kept_score = 0;        // its score (read when has_kept)
    int64_t episodes_to_judge = 1;
  };
  // What an episode's end asks of the trainer.
  struct Outcome {
    bool keep = false;     // keep the policy that ran the episode (before the batch)
    int64_t updates = 0;   // the batch to make now (0: go on judging)
  };

  // Takes the policy_checkpoint_* fields (validated by LearnerConfig).
  explicit PolicyCheckpointRule(const LearnerConfig& config);

  // A judged training episode ended after `length` steps with `episode_return`.
  Outcome episode_end(int64_t length, double episode_return);
  // Steps of an episode that is not judged (one the environment cut short):
  // the next batch makes their updates.
  void add_steps(int64_t steps) { state_.steps_owed += steps; }
  // Before the update that follows `updates_made` updates: late begins at
  // policy_checkpoint_late_updates.
  void before_update(int64_t updates_made);

  const State& state() const { return state_; }
  // Throws std::invalid_argument, changing nothing, for a state no run of
  // this rule can reach (negative counters, non-finite scores, a judgement
  // longer than the rule's).
  void set_state(const State& state);

 private:
  Outcome batch(bool keep);

  int late_episodes_;
  int64_t late_updates_;
  double decay_;
  State state_;
};

}  // namespace opac
