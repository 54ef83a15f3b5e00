// The trainer over an environment that goes away mid-episode
// (EnvironmentInterrupted, what RosEnvironment throws when its sim node dies
// or restarts): training drops the step and the episode and starts a new one
// from reset(); an evaluation reruns the interrupted episode from its seed.
#include <gtest/gtest.h>

#include <algorithm>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "opac/training/trainer.hpp"
#include "opac/sim/task_registry.hpp"

namespace opac {
namespace {

// A task that throws EnvironmentInterrupted at the given step() calls
// (counted from 1 over the whole life of the object) and records every call.
class FlakyEnvironment : public Environment {
 public:
  FlakyEnvironment(std::set<int64_t> interrupt_at) : task_(make_task("inverted_pendulum", "", 100)),
                                                     interrupt_at_(std::move(interrupt_at)) {}
  const EnvironmentInfo& info() const override { return task_->info(); }
  const std::vector<double>& reset(uint64_t seed) override {
    calls.push_back('r');
    lost_ = false;
    return task_->reset(seed);
  }
  StepResult step(const std::vector<double>& action) override {
    if (lost_) throw std::logic_error("step after an interruption without a reset");
    ++step_calls;
    if (interrupt_at_.count(step_calls) != 0) {
      calls.push_back('x');
      lost_ = true;
      throw EnvironmentInterrupted("the test's environment went away");
    }
    calls.push_back('s');
    ++steps_done;
    return task_->step(action);
  }
  const std::vector<double>& observation() const override { return task_->observation(); }
  int steps() const override { return task_->steps(); }

  std::string calls;  // r = reset, s = step, x = interrupted step
  int64_t step_calls = 0;
  int64_t steps_done = 0;

 private:
  std::unique_ptr<MujocoTask> task_;
  std::set<int64_t> interrupt_at_;
  bool lost_ = false;
};

TrainerConfig config() {
  TrainerConfig c;
  c.total_steps = 400;
  c.random_steps = 100;
  c.eval_interval = 0;
  c.eval_episodes = 3;
  c.value_episodes = 0;
  c.replay_capacity = 1000;
  c.progress_interval_s = 1e9;
  return c;
}

LearnerConfig learner(const Environment& env) {
  LearnerConfig c = LearnerConfig::preset_config("sac", env.info().obs_dim, env.info().act_dim);
  c.hidden = {16, 16};
  c.batch_size = 16;
  return c;
}

TEST(Interruptions, TrainingDropsTheStepAndTheEpisodeAndStartsAfresh) {
  FlakyEnvironment train({30, 31, 250}), eval({});
  Trainer t(config(), learner(train), train, eval);
  t.train(0);
  const TrainerProgress p = t.progress();
  // Every step of the run was a step the environment took.
  EXPECT_EQ(p.step, 400);
  EXPECT_EQ(train.steps_done, 400);
  EXPECT_EQ(p.interruptions, 3);
  // After every interruption the trainer reset before stepping again
  // (FlakyEnvironment throws otherwise), so no transition spans the gap.
  size_t at = 0, seen = 0;
  while ((at = train.calls.find('x', at)) != std::string::npos) {
    ASSERT_LT(at + 1, train.calls.size());
    EXPECT_EQ(train.calls[at + 1], 'r') << "call " << at + 1 << " after an interruption";
    ++at;
    ++seen;
  }
  EXPECT_EQ(seen, 3u);
  // The interrupted episodes are not counted as finished.
  const int64_t resets = static_cast<int64_t>(std::count(train.calls.begin(), train.calls.end(), 'r'));
  EXPECT_EQ(p.episodes, resets - 3 - 1) << "resets: every finished episode, the dropped ones and the open one";
}

TEST(Interruptions, AnInterruptedEvaluationEpisodeIsRunAgainFromItsSeed) {
  FlakyEnvironment train_a({}), eval_a({});
  FlakyEnvironment train_b({}), eval_b({3, 9});
  Trainer a(config(), learner(train_a), train_a, eval_a);
  Trainer b(config(), learner(train_b), train_b, eval_b);
  a.train(200);
  b.train(200);
  const EvaluationResult x = a.evaluate(3);
  const EvaluationResult y = b.evaluate(3);
  EXPECT_EQ(x.returns, y.returns);
  EXPECT_EQ(x.lengths, y.lengths);
  EXPECT_EQ(std::count(eval_b.calls.begin(), eval_b.calls.end(), 'x'), 2);
  EXPECT_EQ(std::count(eval_b.calls.begin(), eval_b.calls.end(), 'r'), 3 + 2) << eval_b.calls;
}

TEST(Interruptions, AnEnvironmentThatKeepsGoingAwayEndsTheEvaluation) {
  std::set<int64_t> always;
  for (int64_t k = 1; k <= 100; ++k) always.insert(k);
  FlakyEnvironment train({}), eval(always);
  Trainer t(config(), learner(train), train, eval);
  EXPECT_THROW(t.evaluate(1), EnvironmentInterrupted);
  // The trainer is still usable.
  EXPECT_EQ(t.train(10), 10);
}

}  // namespace
}  // namespace opac
