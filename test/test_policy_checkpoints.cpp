// TD7's policy checkpoints: the rule on its own (training/
// policy_checkpoints.cpp), and the trainer under it on the small
// InvertedPendulum rig: updates in batches at the ends of judged episodes,
// evaluations and best.bin of the kept policy, an exact resume, and the
// checkpoint section's refusals.
//
//   Rule         keeping and not keeping, the late judgement, its decay,
//                steps of an episode not judged, refused states
//   Schedule     the trainer's updates follow the judged episodes' steps
//   KeptPolicy   evaluations, checkpoint.bin and best.bin hold the kept one,
//                and --describe says what the section holds
//   Resume       bit-identical across a stop with updates owed, late too
//   BadState     damaged sections refused, naming what is wrong
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "opac/deployment/policy_controller.hpp"
#include "opac/io/checkpoint_file.hpp"
#include "opac/training/checkpoint_description.hpp"
#include "opac/training/policy_checkpoints.hpp"
#include "opac/training/run_state.hpp"
#include "opac/training/trainer.hpp"
#include "core_test_support.hpp"
#include "trainer_rig.hpp"

namespace opac {
namespace {

using opac_test::expect_throw_with;
using opac_test::kEpisodeLimit;
using opac_test::Rig;
using opac_test::small_config;
using opac_test::small_learner;
using opac_test::TempDir;

LearnerConfig rule_config(int late_episodes, int64_t late_updates, double decay) {
  LearnerConfig c = small_learner();
  c.policy_checkpoints = true;
  c.policy_checkpoint_episodes = late_episodes;
  c.policy_checkpoint_late_updates = late_updates;
  c.policy_checkpoint_decay = decay;
  return c;
}

// ---- Rule -------------------------------------------------------------------

TEST(Rule, EarlyEveryEpisodeJudgesItsPolicyAndEndsInABatch) {
  PolicyCheckpointRule rule(rule_config(5, 1000, 0.5));
  // The first policy is kept whatever it scores.
  PolicyCheckpointRule::Outcome o = rule.episode_end(30, -7.0);
  EXPECT_TRUE(o.keep);
  EXPECT_EQ(o.updates, 30);
  EXPECT_DOUBLE_EQ(rule.state().kept_score, -7.0);
  // A lower return: not kept, and the batch is made.
  o = rule.episode_end(12, -9.0);
  EXPECT_FALSE(o.keep);
  EXPECT_EQ(o.updates, 12);
  EXPECT_DOUBLE_EQ(rule.state().kept_score, -7.0);
  // The same score keeps (not below), a higher one too.
  EXPECT_TRUE(rule.episode_end(4, -7.0).keep);
  o = rule.episode_end(8, 3.0);
  EXPECT_TRUE(o.keep);
  EXPECT_EQ(o.updates, 8);
  EXPECT_DOUBLE_EQ(rule.state().kept_score, 3.0);
  EXPECT_EQ(rule.state().steps_owed, 0);
  EXPECT_EQ(rule.state().episodes_judged, 0);
}

TEST(Rule, LateAPolicyIsJudgedOnSeveralEpisodesByTheirLowestReturn) {
  PolicyCheckpointRule rule(rule_config(3, 100, 0.5));
  ASSERT_TRUE(rule.episode_end(10, 40.0).keep);
  rule.before_update(99);  // not yet late
  EXPECT_EQ(rule.state().episodes_to_judge, 1);
  rule.before_update(100);  // late begins: the score decays once
  EXPECT_EQ(rule.state().episodes_to_judge, 3);
  EXPECT_DOUBLE_EQ(rule.state().kept_score, 20.0);
  rule.before_update(101);
  EXPECT_DOUBLE_EQ(rule.state().kept_score, 20.0);
  // Three episodes at or above 20: kept with the lowest of them.
  EXPECT_EQ(rule.episode_end(5, 50.0).updates, 0);
  EXPECT_EQ(rule.episode_end(6, 25.0).updates, 0);
  PolicyCheckpointRule::Outcome o = rule.episode_end(7, 30.0);
  EXPECT_TRUE(o.keep);
  EXPECT_EQ(o.updates, 18);
  EXPECT_DOUBLE_EQ(rule.state().kept_score, 25.0);
  // One below the score ends the judgement at once, with every step owed.
  EXPECT_EQ(rule.episode_end(9, 60.0).updates, 0);
  o = rule.episode_end(4, 24.0);
  EXPECT_FALSE(o.keep);
  EXPECT_EQ(o.updates, 13);
  EXPECT_DOUBLE_EQ(rule.state().kept_score, 25.0);
}

TEST(Rule, StepsOfAnEpisodeNotJudgedGoIntoTheNextBatch) {
  PolicyCheckpointRule rule(rule_config(3, 100, 0.5));
  rule.add_steps(17);
  EXPECT_EQ(rule.episode_end(5, 1.0).updates, 22);
}

TEST(Rule, AStateNoRunReachesIsRefusedChangingNothing) {
  PolicyCheckpointRule rule(rule_config(3, 100, 0.5));
  rule.episode_end(10, 40.0);
  const PolicyCheckpointRule::State before = rule.state();
  auto refused = [&](PolicyCheckpointRule::State s, const std::string& why) {
    SCOPED_TRACE(why);
    expect_throw_with<std::invalid_argument>([&] { rule.set_state(s); }, {"policy checkpoints", why});
    EXPECT_EQ(rule.state().kept_score, before.kept_score);
    EXPECT_EQ(rule.state().steps_owed, before.steps_owed);
  };
  PolicyCheckpointRule::State s = before;
  s.steps_owed = -1;
  refused(s, "negative");
  s = before;
  s.episodes_to_judge = 7;
  refused(s, "on 7 episodes, this rule on 1 or 3");
  s = before;
  s.episodes_judged = 1;  // judged on 1 episode: that judgement has ended
  refused(s, "should have ended");
  s = before;
  s.episodes_to_judge = 3;
  s.episodes_judged = 2;
  s.steps_owed = 1;
  refused(s, "fewer steps owed");
  s = before;
  s.kept_score = std::numeric_limits<double>::infinity();
  refused(s, "not finite");
  // A state it reached loads.
  s = before;
  s.episodes_to_judge = 3;
  s.episodes_judged = 2;
  s.steps_owed = 9;
  rule.set_state(s);
  EXPECT_EQ(rule.state().steps_owed, 9);
}

// ---- The trainer under them ---------------------------------------------------

TrainerConfig schedule_config(uint64_t seed) {
  TrainerConfig c = small_config(seed);
  c.total_steps = 500;
  return c;
}

// Step by step: the updates made are the steps of the judged episodes (those
// begun from random_steps on) that ended before the step, no more, no less.
TEST(Schedule, UpdatesAreTheJudgedEpisodesStepsMadeAtTheirEnds) {
  const TrainerConfig config = schedule_config(31);
  Rig rig(config, rule_config(3, 1000000, 0.9));
  int64_t owed = 0, episodes = 0, judged = 0;
  while (rig->step() < config.total_steps) {
    ASSERT_EQ(rig->train(1), 1);
    const TrainerProgress p = rig->progress();
    EXPECT_EQ(p.updates, owed) << "at step " << p.step;
    if (p.episodes > episodes) {
      episodes = p.episodes;
      if (p.step - p.last_episode_length >= config.random_steps) {
        owed += p.last_episode_length;
        ++judged;
      }
    }
  }
  EXPECT_GT(judged, 2);
  EXPECT_GT(owed, 0);
}

// The policy the trainer evaluates is the kept one: checkpoint.bin's policy
// gives the trainer's evaluation episode for episode, and it is not the
// learner's current policy; best.bin's gives its best evaluation.
TEST(KeptPolicy, EvaluationsAndBothCheckpointsHoldTheKeptPolicy) {
  TempDir dir;
  TrainerConfig config = schedule_config(32);
  config.output_dir = dir.file("run");
  Rig rig(config, rule_config(3, 1000000, 0.9));
  ASSERT_EQ(rig->train(0), config.total_steps);
  const std::string path = dir.file("kept.bin");
  rig->save_checkpoint(path, false);

  auto evaluate = [&](Policy& policy) {
    auto env = make_task("inverted_pendulum", "", kEpisodeLimit);
    std::vector<double> returns;
    for (int i = 0; i < config.eval_episodes; ++i) {
      std::vector<double> obs = env->reset(rig->eval_episode_seed(i)), action;
      double sum = 0;
      for (;;) {
        policy.act(obs, action);
        const StepResult r = env->step(action);
        sum += r.reward;
        if (r.done()) break;
        obs = env->observation();
      }
      returns.push_back(sum);
    }
    return returns;
  };
  CheckpointPolicy kept = read_checkpoint_policy(path);
  EXPECT_NE(kept.policy->parameters(), rig->learner().policy_snapshot().parameters());
  EXPECT_EQ(evaluate(*kept.policy), rig->evaluate(config.eval_episodes).returns);

  const CheckpointPolicy best = read_checkpoint_policy(rig->best_checkpoint_path());
  ASSERT_FALSE(best.evaluations.empty());
  EXPECT_EQ(evaluate(*best.policy), best.evaluations.back().returns);

  const std::string json = describe_checkpoint_json(path);
  EXPECT_TRUE(opac_test::contains(json, "\"policy_checkpoints\": {\"episodes_judged\": ")) << json;
  EXPECT_TRUE(opac_test::contains(json, "\"kept\": true, \"kept_score\": ")) << json;
  EXPECT_TRUE(opac_test::contains(json, "\"kept_parameters\": " + std::to_string(kept.policy->parameters().size())))
      << json;
  Rig plain(config, small_learner());
  plain->save_checkpoint(path, false);
  EXPECT_TRUE(opac_test::contains(describe_checkpoint_json(path), "\"policy_checkpoints\": null,")) << json;
}

// A stop at an episode's end leaves that episode's batch owed: the
// checkpoint holds it, and the resumed run is the whole run bit for bit,
// through the late judgement (from update 150, three episodes) too.
TEST(Resume, AcrossOwedUpdatesAndTheLateJudgementIsExact) {
  TempDir dir;
  const TrainerConfig config = schedule_config(33);
  for (const char* preset : {"opac_mean", "td7"}) {
    SCOPED_TRACE(preset);
    LearnerConfig learner = small_learner("inverted_pendulum", preset);
    learner.sale_zs_dim = 16;
    learner.sale_hidden = 32;
    learner.target_refresh_interval = 40;
    learner.policy_checkpoints = true;
    learner.policy_checkpoint_episodes = 3;
    learner.policy_checkpoint_late_updates = 150;

    Rig a(config, learner), whole(config, learner);
    ASSERT_EQ(a->train(260), 260);
    a->request_stop_at_episode_end();
    const int64_t first = 260 + a->train(0);
    const std::string path = dir.file(std::string(preset) + ".bin");
    a->save_checkpoint(path, true);
    const RunState s = decode_run_state(read_checkpoint_file(path), 4, 1, config.replay_capacity);
    ASSERT_TRUE(s.policy_checkpoints);
    EXPECT_GT(s.policy_checkpoints->updates_owed, 0);
    EXPECT_FALSE(s.policy_checkpoints->kept.empty());

    Rig b(config, learner);
    b->load_checkpoint(path);
    EXPECT_EQ(b->train(0), config.total_steps - first);
    ASSERT_EQ(whole->train(0), config.total_steps);
    EXPECT_GT(whole->progress().updates, 150);
    EXPECT_EQ(b->learner().save_state(), whole->learner().save_state());
    EXPECT_EQ(b->progress().updates, whole->progress().updates);
    EXPECT_EQ(b->run_state(false).policy_checkpoints->kept, whole->run_state(false).policy_checkpoints->kept);
    const auto eb = b->evaluations(), ew = whole->evaluations();
    ASSERT_EQ(eb.size(), ew.size());
    for (size_t i = 0; i < eb.size(); ++i) EXPECT_EQ(eb[i].returns, ew[i].returns);
  }
}

// ---- Bad states ---------------------------------------------------------------

class BadState : public ::testing::Test {
 protected:
  void SetUp() override {
    rig_ = std::make_unique<Rig>(schedule_config(34), rule_config(3, 1000000, 0.9));
    ASSERT_EQ((*rig_)->train(300), 300);
    state_ = (*rig_)->run_state(true);
    ASSERT_TRUE(state_.policy_checkpoints && !state_.policy_checkpoints->kept.empty());
  }
  // `s` written as a checkpoint is refused with `parts`, and the trainer is as it was.
  void expect_refused(const RunState& s, const std::vector<std::string>& parts) {
    const std::string path = dir_.file("bad.bin");
    write_checkpoint_file(path, encode_run_state(s), 1);
    Trainer& t = **rig_;
    const std::vector<uint8_t> before = t.learner().save_state();
    const int64_t step = t.step();
    expect_throw_with<std::runtime_error>([&] { t.load_checkpoint(path); }, parts);
    EXPECT_EQ(t.learner().save_state(), before);
    EXPECT_EQ(t.step(), step);
  }
  TempDir dir_;
  std::unique_ptr<Rig> rig_;
  RunState state_;
};

TEST_F(BadState, AKeptFlagWithoutAPolicy) {
  state_.policy_checkpoints->kept.clear();
  expect_refused(state_, {"has kept a policy and holds none"});
}

TEST_F(BadState, AKeptPolicyOfAnotherShape) {
  state_.policy_checkpoints->kept.pop_back();
  expect_refused(state_, {"parameters given, the policy has"});
}

TEST_F(BadState, ANonFiniteKeptPolicy) {
  state_.policy_checkpoints->kept[3] = std::numeric_limits<float>::quiet_NaN();
  expect_refused(state_, {"kept policy"});
}

TEST_F(BadState, AJudgementTheRuleCannotMake) {
  state_.policy_checkpoints->rule.episodes_to_judge = 4;
  expect_refused(state_, {"on 4 episodes, this rule on 1 or 3"});
}

TEST_F(BadState, NegativeUpdatesOwed) {
  state_.policy_checkpoints->updates_owed = -2;
  expect_refused(state_, {"negative number of updates"});
}

TEST_F(BadState, NoSectionAtAll) {
  state_.policy_checkpoints.reset();
  expect_refused(state_, {"no state of the policy checkpoints"});
}

TEST_F(BadState, TheGoodStateStillLoads) {
  const std::string path = dir_.file("good.bin");
  write_checkpoint_file(path, encode_run_state(state_), 1);
  ASSERT_EQ((*rig_)->train(20), 20);
  (*rig_)->load_checkpoint(path);
  EXPECT_EQ((*rig_)->step(), 300);
  EXPECT_EQ((*rig_)->run_state(false).policy_checkpoints->kept, state_.policy_checkpoints->kept);
}

}  // namespace
}  // namespace opac
