// The run state of a training run (src/rl/run_state.cpp), as the agent's
// Status.state reports it.
#include <gtest/gtest.h>

#include <string>

#include "opac/rl/run_state.hpp"

namespace opac {
namespace {

TrainerProgress at(int64_t step, int64_t total) {
  TrainerProgress p;
  p.step = step;
  p.total_steps = total;
  return p;
}

TEST(RunState, Names) {
  EXPECT_STREQ(to_string(RunState::kIdle), "idle");
  EXPECT_STREQ(to_string(RunState::kTraining), "training");
  EXPECT_STREQ(to_string(RunState::kPaused), "paused");
  EXPECT_STREQ(to_string(RunState::kFinished), "finished");
  EXPECT_STREQ(to_string(RunState::kDiverged), "diverged");
}

TEST(RunState, FromProgressAndTheDriversFlags) {
  EXPECT_EQ(run_state(at(0, 100), false, false), RunState::kIdle);
  EXPECT_EQ(run_state(at(40, 100), false, false), RunState::kIdle);  // a train(N) call that reached its N
  EXPECT_EQ(run_state(at(40, 100), true, false), RunState::kTraining);
  EXPECT_EQ(run_state(at(40, 100), false, true), RunState::kPaused);
  EXPECT_EQ(run_state(at(100, 100), false, false), RunState::kFinished);
  // Finished wins over a pause that came with the last step; training wins over all.
  EXPECT_EQ(run_state(at(100, 100), false, true), RunState::kFinished);
  EXPECT_EQ(run_state(at(100, 100), true, true), RunState::kTraining);
}

TEST(RunState, NothingDivergesBeforeTheTrainerReportsIt) {
  EXPECT_FALSE(diverged(at(40, 100)));
}

}  // namespace
}  // namespace opac
