// rostest (test/agent_signals.test): SIGINT to a training agent stops it
// after the current step with a final checkpoint, replay buffer included,
// and the process exits 0 within 10 s.
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <signal.h>

#include <string>

#include "agent_client.hpp"
#include "node_process.hpp"
#include "opac/io/checkpoint_file.hpp"
#include "opac/training/run_state.hpp"
#include "ros_test_support.hpp"

namespace {

using opac_test::AgentClient;
using opac_test::describe;
using opac_test::pid_of;
using opac_test::wait_for;

TEST(AgentSignals, SigintWritesTheLastStepTrainedAndExits) {
  std::string log_root;
  ASSERT_TRUE(ros::NodeHandle("~").getParam("log_root", log_root));
  AgentClient agent("/opac");
  ASSERT_TRUE(agent.connect());
  ASSERT_TRUE(agent.train(0).success);
  ASSERT_TRUE(agent.wait_status([](const opac::Status& s) { return s.training && s.step >= 1500; }, 120.0))
      << describe(agent.status());
  const uint64_t seen = agent.status().step;
  const int pid = pid_of("/opac_agent");
  ASSERT_GT(pid, 0);
  const ros::WallTime sent = ros::WallTime::now();
  ASSERT_EQ(::kill(pid, SIGINT), 0);
  // The process is gone (kill(pid, 0) fails) within 10 s.
  EXPECT_TRUE(wait_for([pid] { return ::kill(pid, 0) != 0; }, 10.0)) << "the agent still runs 10 s after SIGINT";
  EXPECT_LT((ros::WallTime::now() - sent).toSec(), 10.0);

  const opac::RunState s = opac::decode_run_state(opac::read_checkpoint_file(log_root + "/agent/checkpoint.bin"), 4, 1, 200000);
  EXPECT_GE(static_cast<uint64_t>(s.step), seen) << "the checkpoint holds an older step than the agent had reached";
  EXPECT_LT(s.step, 100000);
  ASSERT_NE(s.replay_buffer, nullptr) << "trainer/checkpoint_replay_buffer is set";
  EXPECT_EQ(static_cast<int64_t>(s.replay_buffer->size()), s.step) << "every step trained is in the buffer";
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_agent_signals");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
