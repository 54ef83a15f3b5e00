// The task's messages (opac/ros/task_messages.hpp): a task's info through
// GetTaskInfo and back is the same info, and an observation message carries
// a step's result and observation, keeping the sim's own counters.
#include <gtest/gtest.h>

#include "opac/ros/task_messages.hpp"

namespace {

using namespace opac;

TEST(TaskMessages, InfoThroughGetTaskInfoAndBack) {
  EnvironmentInfo info;
  info.name = "reach";
  info.obs_dim = 7;
  info.act_dim = 2;
  info.ctrl_low = {-1.0, -2.5};
  info.ctrl_high = {1.0, 2.5};
  info.joint_names = {"shoulder", "elbow"};
  info.actuator_names = {"m_shoulder", "m_elbow"};
  info.dt = 0.02;
  info.episode_limit = 200;
  info.spec_hash = "0123456789abcdef";
  info.spec_file = "/a/reach.yaml";
  info.spec_text = "name: reach\n";
  opac::GetTaskInfo::Response res;
  res.mode = "lockstep";
  to_message(info, res);
  EXPECT_EQ(res.mode, "lockstep");  // the sim's own fields stay
  const EnvironmentInfo back = from_message(res);
  EXPECT_EQ(back.name, info.name);
  EXPECT_EQ(back.obs_dim, info.obs_dim);
  EXPECT_EQ(back.act_dim, info.act_dim);
  EXPECT_EQ(back.ctrl_low, info.ctrl_low);
  EXPECT_EQ(back.ctrl_high, info.ctrl_high);
  EXPECT_EQ(back.joint_names, info.joint_names);
  EXPECT_EQ(back.actuator_names, info.actuator_names);
  EXPECT_EQ(back.dt, info.dt);
  EXPECT_EQ(back.episode_limit, info.episode_limit);
  EXPECT_EQ(back.spec_hash, info.spec_hash);
  EXPECT_EQ(back.spec_file, info.spec_file);
  EXPECT_EQ(back.spec_text, info.spec_text);
}

TEST(TaskMessages, StepAndResetIntoAnObservation) {
  opac::Observation msg;
  msg.observation.assign(3, 0.0);
  msg.episode = 4;
  msg.rejected_commands = 2;
  StepResult r;
  r.reward = 1.5;
  r.truncated = true;
  set_step(msg, ros::Time(12.5), 7, r, {1.0, 2.0, 3.0});
  EXPECT_EQ(msg.header.stamp, ros::Time(12.5));
  EXPECT_EQ(msg.step, 7u);
  EXPECT_EQ(msg.observation, (std::vector<double>{1.0, 2.0, 3.0}));
  EXPECT_EQ(msg.episode, 4u);
  EXPECT_EQ(msg.rejected_commands, 2u);
  const StepResult back = step_result(msg);
  EXPECT_EQ(back.reward, 1.5);
  EXPECT_FALSE(back.terminal);
  EXPECT_TRUE(back.truncated);
  set_reset(msg, ros::Time(13.0), {4.0, 5.0, 6.0});
  EXPECT_EQ(msg.step, 0u);
  EXPECT_EQ(msg.reward, 0.0);
  EXPECT_FALSE(step_result(msg).done());
  EXPECT_EQ(msg.observation, (std::vector<double>{4.0, 5.0, 6.0}));
}

}  // namespace
