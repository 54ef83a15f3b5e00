// How training ends other than by reaching its target, on the in-process
// InvertedPendulum task with small networks:
//
//   StopRequests         a request before train() ends the next call at once;
//                        a stop during a periodic evaluation abandons it and
//                        the resumed run evaluates that step first
//   Divergence           natural divergences (rewards of 1e38, a learning
//                        rate of 1e30): training stops naming the network and
//                        the step, no checkpoint of that state is written,
//                        save_checkpoint refuses, evaluate() and progress()
//                        work, loading a checkpoint recovers
//   PeriodicCheckpoints  a periodic checkpoint that fails does not end
//                        training; it is reported and the next interval
//                        tries again
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "opac/training/run_state.hpp"
#include "opac/training/trainer.hpp"
#include "opac/sim/environment.hpp"
#include "opac/sim/task_registry.hpp"
#include "core_test_support.hpp"
#include "trainer_rig.hpp"

namespace opac {
namespace {

namespace fs = std::filesystem;
using opac_test::contains;
using opac_test::expect_throw_with;
using opac_test::kEpisodeLimit;
using opac_test::Rig;
using opac_test::small_config;
using opac_test::small_learner;
using opac_test::TempDir;
using opac_test::temp_files;

// An InvertedPendulum whose every step also passes through `on_step` (with
// the count of steps taken by this environment, from 1), which may change
// the result.
class WatchedTask : public Environment {
 public:
  explicit WatchedTask(std::function<void(int64_t, StepResult&)> on_step)
      : task_(make_task("inverted_pendulum", "", kEpisodeLimit)), on_step_(std::move(on_step)) {}
  const EnvironmentInfo& info() const override { return task_->info(); }
  const std::vector<double>& reset(uint64_t seed) override { return task_->reset(seed); }
  StepResult step(const std::vector<double>& action) override {
    StepResult r = task_->step(action);
    on_step_(++steps_taken_, r);
    return r;
  }
  const std::vector<double>& observation() const override { return task_->observation(); }
  int steps() const override { return task_->steps(); }

 private:
  std::unique_ptr<MujocoTask> task_;
  std::function<void(int64_t, StepResult&)> on_step_;
  int64_t steps_taken_ = 0;
};

std::unique_ptr<Environment> plain_task() { return make_task("inverted_pendulum", "", kEpisodeLimit); }

// ---------------------------------------------------------------------------
// Stop requests
// ---------------------------------------------------------------------------

TEST(StopRequests, ARequestBeforeTrainEndsTheNextCallAtOnce) {
  Rig rig(small_config(3), small_learner());
  EXPECT_EQ(rig->progress().stop_reason, StopReason::kNone);
  rig->request_stop();
  EXPECT_EQ(rig->train(100), 0);
  EXPECT_EQ(rig->step(), 0);
  EXPECT_EQ(rig->progress().stop_reason, StopReason::kStopRequested);
  // The request was used up by that call.
  EXPECT_EQ(rig->train(100), 100);
  EXPECT_EQ(rig->progress().stop_reason, StopReason::kReachedTarget);
  EXPECT_STREQ(to_string(StopReason::kStopRequested), "stop requested");
}

TEST(StopRequests, AStopDuringAPeriodicEvaluationAbandonsItAndTheResumedRunRunsItFirst) {
  TempDir dir;
  TrainerConfig config = small_config(4);
  config.total_steps = 400;
  config.eval_interval = 200;
  config.value_episodes = 2;
  config.output_dir = dir.path();
  Trainer* trainer = nullptr;
  int64_t eval_steps = 0;
  // The evaluation environment asks for a stop in the middle of the first
  // periodic evaluation (its second step; an episode lasts one step or more).
  auto eval = std::make_unique<WatchedTask>([&](int64_t, StepResult&) {
    if (++eval_steps == 2) trainer->request_stop();
  });
  Rig rig(config, small_learner(), plain_task(), std::move(eval));
  trainer = rig.trainer.get();
  EXPECT_EQ(rig->train(0), 200);
  EXPECT_EQ(rig->progress().stop_reason, StopReason::kStopRequested);
  EXPECT_TRUE(rig->evaluations().empty());  // abandoned, not recorded
  EXPECT_TRUE(rig->value_rows().empty());
  rig->save_run_checkpoint();

  config.output_dir = dir.file("resumed");
  Rig resumed(config, small_learner());
  resumed->load_checkpoint(rig->default_checkpoint_path());
  ASSERT_EQ(resumed->step(), 200);
  EXPECT_EQ(resumed->train(0), 200);
  const auto evals = resumed->evaluations();
  ASSERT_EQ(evals.size(), 2u);
  EXPECT_EQ(evals[0].step, 200);
  EXPECT_EQ(evals[1].step, 400);
  EXPECT_EQ(opac_test::read_bytes(dir.file("resumed/eval.csv")).empty(), false);
}

// A stop at the end of the episode in progress (what opac_train does on
// SIGTERM): the checkpoint written then, with the replay buffer, resumes to
// the same learner, buffer, evaluations and episodes as a run that never
// stopped. A stop after the current step (mid-episode) does not: the resumed
// run starts a new episode where the other goes on.
TEST(StopRequests, AStopAtTheEpisodeEndResumesExactlyAndAMidEpisodeStopDoesNot) {
  TempDir dir;
  TrainerConfig config = small_config(11);
  config.total_steps = 700;
  config.checkpoint_replay_buffer = true;
  Rig whole(config, small_learner());
  whole->train(0);

  for (const bool at_episode_end : {true, false}) {
    SCOPED_TRACE(at_episode_end ? "at the episode end" : "after the step");
    config.output_dir = dir.file(at_episode_end ? "end" : "step");
    Trainer* trainer = nullptr;
    // The request comes at step 333, inside an episode.
    auto train = std::make_unique<WatchedTask>([&](int64_t step, StepResult& r) {
      if (step == 333) {
        EXPECT_FALSE(r.terminal || r.truncated) << "step 333 ends an episode: pick another";
        if (at_episode_end) {
          trainer->request_stop_at_episode_end();
        } else {
          trainer->request_stop();
        }
      }
    });
    Rig stopped(config, small_learner(), std::move(train), plain_task());
    trainer = stopped.trainer.get();
    const int64_t taken = stopped->train(0);
    EXPECT_EQ(stopped->progress().stop_reason, StopReason::kStopRequested);
    if (at_episode_end) {
      EXPECT_GT(taken, 333);  // the episode went on to its end
    } else {
      EXPECT_EQ(taken, 333);
    }
    stopped->save_run_checkpoint();

    config.output_dir = dir.file(at_episode_end ? "end_resumed" : "step_resumed");
    Rig resumed(config, small_learner());
    resumed->load_checkpoint(stopped->default_checkpoint_path());
    resumed->train(0);
    RunState a = resumed->run_state(true), b = whole->run_state(true);
    a.wall_s = b.wall_s = 0;
    for (auto& e : a.evaluations) e.wall_s = 0;
    for (auto& e : b.evaluations) e.wall_s = 0;
    if (at_episode_end) {
      EXPECT_EQ(encode_run_state(a), encode_run_state(b));
    } else {
      EXPECT_NE(encode_run_state(a), encode_run_state(b));
    }
  }
}

// ---------------------------------------------------------------------------
// Divergence
// ---------------------------------------------------------------------------

// Rewards of 1e38 from step 250 on (finite, but their squared errors are
// not): training stops at the first update that samples one.
TEST(Divergence, HugeRewardsStopTrainingNamingTheCriticAndKeepTheLastGoodCheckpoint) {
  TempDir dir;
  TrainerConfig config = small_config(5);
  config.total_steps = 1000;
  config.eval_interval = 0;
  config.checkpoint_interval = 100;
  config.output_dir = dir.path();
  auto huge = std::make_unique<WatchedTask>([](int64_t step, StepResult& r) {
    if (step >= 250) r.reward = 1e38;
  });
  Rig rig(config, small_learner(), std::move(huge), plain_task());
  std::vector<int64_t> checkpoints;
  rig->set_checkpoint_callback([&](const CheckpointReport& r) {
    EXPECT_EQ(r.error, "");
    checkpoints.push_back(r.step);
  });
  const int64_t taken = rig->train(0);
  const TrainerProgress p = rig->progress();
  ASSERT_TRUE(p.diverged);
  EXPECT_GE(taken, 250);
  EXPECT_LT(taken, 300);  // 32 of 250-odd samples: one is huge within a few steps
  EXPECT_EQ(p.stop_reason, StopReason::kDiverged);
  EXPECT_EQ(p.divergence, "training diverged at step " + std::to_string(taken) + ": critic 1: its loss is +inf");
  EXPECT_FALSE(p.training);
  EXPECT_EQ(checkpoints, (std::vector<int64_t>{100, 200}));
  EXPECT_EQ(p.last_checkpoint_step, 200);

  // The last good checkpoint is the newest; no diverged state was saved.
  rig->set_checkpoint_callback(nullptr);
  Rig other(small_config(5), small_learner());
  other->load_latest_checkpoint(rig->default_checkpoint_path());
  EXPECT_EQ(other->step(), 200);
  expect_throw_with<std::logic_error>([&] { rig->save_checkpoint(dir.file("x.bin"), false); },
                                      {"cannot save", "diverged at step " + std::to_string(taken), "critic 1"});
  expect_throw_with<std::runtime_error>([&] { rig->save_run_checkpoint(); }, {"diverged"});
  EXPECT_FALSE(fs::exists(dir.file("x.bin")));
  other->load_checkpoint(rig->default_checkpoint_path());
  EXPECT_EQ(other->step(), 200);
  EXPECT_TRUE(temp_files(dir.path()).empty());
  expect_throw_with<std::logic_error>([&] { rig->train(10); }, {"diverged", "load a checkpoint"});

  // evaluate() and progress() still work: no NaN reached the actor.
  const EvaluationResult e = rig->evaluate(2);
  EXPECT_EQ(e.returns.size(), 2u);
  EXPECT_EQ(rig->progress().step, taken);

  // Loading a checkpoint recovers.
  rig->load_checkpoint(rig->default_checkpoint_path());
  EXPECT_FALSE(rig->progress().diverged);
  EXPECT_EQ(rig->progress().divergence, "");
  EXPECT_EQ(rig->train(20), 20);
}

// A learning rate of 1e30: the critics' parameters reach 1e30 in one step,
// and their values overflow at the next.
TEST(Divergence, AnAbsurdLearningRateStopsTrainingNamingTheNetworkAndTheStep) {
  TrainerConfig config = small_config(6);
  config.eval_interval = 0;
  LearnerConfig learner = small_learner();
  learner.critic_lr = 1e30;
  Rig rig(config, learner);
  const int64_t taken = rig->train(0);
  const TrainerProgress p = rig->progress();
  ASSERT_TRUE(p.diverged);
  EXPECT_LT(taken, config.total_steps);
  EXPECT_TRUE(contains(p.divergence, "training diverged at step " + std::to_string(taken) + ": ")) << p.divergence;
  EXPECT_TRUE(contains(p.divergence, "critic ")) << p.divergence;
  EXPECT_EQ(rig->learner().non_finite_part(), "");  // the step that met it was not taken
}

// The same for the actor: its outputs overflow in the next action it takes
// or in the target policy's.
TEST(Divergence, AnAbsurdActorLearningRateNamesTheActor) {
  for (const char* preset : {"td3", "sac"}) {
    SCOPED_TRACE(preset);
    TrainerConfig config = small_config(6);
    LearnerConfig learner = small_learner("inverted_pendulum", preset);
    learner.actor_lr = 1e30;
    Rig rig(config, learner);
    const int64_t taken = rig->train(0);
    const TrainerProgress p = rig->progress();
    ASSERT_TRUE(p.diverged);
    EXPECT_TRUE(contains(p.divergence, "training diverged at step " + std::to_string(taken) + ": actor")) << p.divergence;
  }
}

// ---------------------------------------------------------------------------
// Periodic checkpoints
// ---------------------------------------------------------------------------

TEST(PeriodicCheckpoints, AFailureDoesNotEndTrainingAndTheNextIntervalRetries) {
  TempDir dir;
  TrainerConfig config = small_config(8);
  config.total_steps = 400;
  config.eval_interval = 0;
  config.checkpoint_interval = 100;
  config.output_dir = dir.path();
  config.progress_interval_s = 1e-9;  // a progress report after every step
  Rig rig(config, small_learner());
  const std::string path = rig->default_checkpoint_path();
  fs::create_directories(path);  // checkpoint.bin cannot be written while it is a folder
  std::vector<CheckpointReport> reports;
  rig->set_checkpoint_callback([&](const CheckpointReport& r) {
    reports.push_back(r);
    if (r.step == 200) fs::remove(path);  // the obstacle goes; the next interval succeeds
  });
  // Reported in progress() until a checkpoint succeeds.
  int reports_with_error = 0;
  rig->set_progress_callback([&](const TrainerProgress& p) {
    if (p.training && p.step >= 100) {
      EXPECT_TRUE(contains(p.last_checkpoint_error, "not a regular file")) << p.step;
      ++reports_with_error;
    }
  });
  EXPECT_EQ(rig->train(150), 150);
  EXPECT_TRUE(contains(rig->progress().last_checkpoint_error, path));
  EXPECT_EQ(rig->progress().last_checkpoint_step, -1);
  EXPECT_GE(reports_with_error, 50);
  rig->set_progress_callback(nullptr);
  EXPECT_EQ(rig->train(0), 250);
  ASSERT_EQ(reports.size(), 4u);
  for (int k = 0; k < 2; ++k) {
    EXPECT_EQ(reports[k].step, 100 * (k + 1));
    EXPECT_EQ(reports[k].path, path);
    EXPECT_TRUE(contains(reports[k].error, path)) << reports[k].error;
    EXPECT_TRUE(contains(reports[k].error, "not a regular file")) << reports[k].error;
  }
  EXPECT_EQ(reports[2].error, "");
  EXPECT_EQ(reports[3].error, "");
  const TrainerProgress p = rig->progress();
  EXPECT_EQ(p.last_checkpoint_error, "");
  EXPECT_EQ(p.last_checkpoint_step, 400);
  Rig other(small_config(8), small_learner());
  other->load_checkpoint(path);
  EXPECT_EQ(other->step(), 400);
  EXPECT_TRUE(temp_files(dir.path()).empty());
}

}  // namespace
}  // namespace opac
