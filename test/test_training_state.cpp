// The run state of a training run (src/training/training_state.cpp), as the agent's
// Status.state reports it.
#include <gtest/gtest.h>

#include <string>

#include "opac/training/training_state.hpp"

namespace opac {
namespace {

TrainerProgress at(int64_t step, int64_t total) {
  TrainerProgress p;
  p.step = step;
  p.total_steps = total;
  return p;
}

TEST(TrainingState, Names) {
  EXPECT_STREQ(to_string(TrainingState::kIdle), "idle");
  EXPECT_STREQ(to_string(TrainingState::kTraining), "training");
  EXPECT_STREQ(to_string(TrainingState::kPaused), "paused");
  EXPECT_STREQ(to_string(TrainingState::kFinished), "finished");
  EXPECT_STREQ(to_string(TrainingState::kDiverged), "diverged");
}

TEST(TrainingState, FromProgressAndTheDriversFlags) {
  EXPECT_EQ(training_state(at(0, 100), false, false), TrainingState::kIdle);
  EXPECT_EQ(training_state(at(40, 100), false, false), TrainingState::kIdle);  // a train(N) call that reached its N
  EXPECT_EQ(training_state(at(40, 100), true, false), TrainingState::kTraining);
  EXPECT_EQ(training_state(at(40, 100), false, true), TrainingState::kPaused);
  EXPECT_EQ(training_state(at(100, 100), false, false), TrainingState::kFinished);
  // Finished wins over a pause that came with the last step; training wins over all.
  EXPECT_EQ(training_state(at(100, 100), false, true), TrainingState::kFinished);
  EXPECT_EQ(training_state(at(100, 100), true, true), TrainingState::kTraining);
}

TEST(TrainingState, NothingDivergesBeforeTheTrainerReportsIt) {
  EXPECT_FALSE(diverged(at(40, 100)));
}

}  // namespace
}  // namespace opac
