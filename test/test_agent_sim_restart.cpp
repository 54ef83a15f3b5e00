// rostest (test/agent_sim_restart.test): the sims die (SIGKILL) and roslaunch
// starts them again (respawn), during training and during an evaluation.
//
//   TrainingSimRestart   the agent notices within a bounded time, says so on
//                        /rosout, drops the step, resets the new sim and
//                        trains to the end
//   EvaluationSimRestart an evaluation that loses its sim reruns the lost
//                        episode and answers what it answers without the kill
//
// As nodelets (agent_sim_restart_nodelets.test, ~nodelet_manager set) a sim
// dies by being unloaded from its manager, which breaks the bond of its
// `nodelet load` process: that exits, and roslaunch starts it again to load
// a new sim. (Killing the loader leads to the same unload, but only after
// the bond's 4 s heartbeat timeout, by when this test's short run is over.)
#include <gtest/gtest.h>
#include <nodelet/NodeletUnload.h>
#include <opac/Observation.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Log.h>
#include <signal.h>

#include <atomic>
#include <cstdio>
#include <mutex>
#include <string>
#include <thread>

#include "agent_client.hpp"
#include "node_process.hpp"
#include "ros_test_support.hpp"

namespace {

using opac_test::AgentClient;
using opac_test::bitwise_equal;
using opac_test::describe;
using opac_test::pid_of;
using opac_test::wait_for;

constexpr double kNoticeTimeout = 10.0;  // wall seconds for the agent to notice a dead sim
constexpr double kTrainTimeout = 150.0;
constexpr uint64_t kTotalSteps = 6000;   // as agent_sim_restart.test sets it
constexpr uint64_t kFirstSteps = 1500;   // trained before the kill
// Episodes of the evaluation that loses its sim: enough (about 1400 steps)
// that the kill, a few steps into the first, lands inside the evaluation
// even when the test's own process runs late on a loaded machine.
constexpr uint32_t kEvalEpisodes = 20;
constexpr int kEvalAttempts = 4;  // tries at a kill inside an evaluation, doubling its episodes

// A sim to take down, with SIGKILL or, as a nodelet, by unloading it from
// ~nodelet_manager. Everything it needs (the process id, the manager's
// service) is looked up when it is made, so that the take-down acts at once:
// an evaluation of a few hundred steps does not wait.
class SimTakedown {
 public:
  explicit SimTakedown(std::string node)
      : node_(std::move(node)), manager_(ros::NodeHandle("~").param<std::string>("nodelet_manager", "")) {
    pid_ = pid_of(node_);
    if (!manager_.empty()) {
      unload_ = ros::NodeHandle().serviceClient<nodelet::NodeletUnload>(manager_ + "/unload_nodelet", true);
      unload_.waitForExistence(ros::Duration(30.0));
    }
  }

  // Takes the sim down, then waits for roslaunch to start its process (the
  // sim or its loader) again.
  void take_down_and_await_respawn() {
    ASSERT_GT(pid_, 0) << "cannot find the process of " << node_;
    if (manager_.empty()) {
      ASSERT_EQ(::kill(pid_, SIGKILL), 0);
    } else {
      nodelet::NodeletUnload unload;
      unload.request.name = node_;
      ASSERT_TRUE(unload_.call(unload)) << manager_ << "/unload_nodelet did not answer";
      ASSERT_TRUE(unload.response.success) << manager_ << " did not unload " << node_;
    }
    EXPECT_TRUE(wait_for(
        [&] {
          const int now = pid_of(node_);
          return now > 0 && now != pid_;
        },
        30.0))
        << node_ << " was not started again";
  }

 private:
  std::string node_, manager_;
  int pid_ = 0;
  ros::ServiceClient unload_;
};

// Lines the agent logs (its publications on /rosout, under the name of the
// node it runs in: ~agent_node).
class AgentLog {
 public:
  AgentLog() : node_(ros::NodeHandle("~").param<std::string>("agent_node", "/opac_agent")) {
    sub_ = ros::NodeHandle().subscribe<rosgraph_msgs::Log>("/rosout", 1000, [this](const rosgraph_msgs::Log::ConstPtr& m) {
      if (m->name != node_) return;
      std::lock_guard<std::mutex> lock(mutex_);
      text_ += m->msg + "\n";
    });
  }
  bool contains(const std::string& part) {
    std::lock_guard<std::mutex> lock(mutex_);
    return text_.find(part) != std::string::npos;
  }
  std::string text() {
    std::lock_guard<std::mutex> lock(mutex_);
    return text_;
  }

 private:
  std::string node_;
  ros::Subscriber sub_;
  std::mutex mutex_;
  std::string text_;
};

class SimRestart : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    agent_ = new AgentClient("/opac");
    log_ = new AgentLog;
  }
  void SetUp() override { ASSERT_TRUE(agent_->connect()) << "the agent did not come up"; }
  static AgentClient* agent_;
  static AgentLog* log_;
};
AgentClient* SimRestart::agent_ = nullptr;
AgentLog* SimRestart::log_ = nullptr;

TEST_F(SimRestart, TrainingSimRestart) {
  // The first 1500 steps, then the rest in a second call, with the kill at
  // once after it: the 4500 steps still to go take seconds, the kill
  // milliseconds, so it lands in mid-training however fast the machine.
  ASSERT_TRUE(agent_->train(kFirstSteps).success);
  ASSERT_TRUE(agent_->wait_status([](const opac::Status& s) { return !s.training && s.step == kFirstSteps; },
                                  kTrainTimeout))
      << describe(agent_->status());
  EXPECT_EQ(agent_->status().train_sim_interruptions, 0u);

  SimTakedown sim("/train/sim");
  ASSERT_TRUE(agent_->train(0).success);
  const ros::WallTime killed = ros::WallTime::now();
  sim.take_down_and_await_respawn();
  EXPECT_TRUE(agent_->wait_status([](const opac::Status& s) { return s.train_sim_interruptions == 1; }, kNoticeTimeout))
      << describe(agent_->status());
  const uint64_t at = agent_->status().step;
  EXPECT_LT((ros::WallTime::now() - killed).toSec(), kNoticeTimeout);
  EXPECT_TRUE(wait_for([] { return log_->contains("went away"); }, kNoticeTimeout)) << log_->text();

  // Training goes on with the new sim, to the end.
  const auto finished = [](const opac::Status& s) { return !s.training && s.step == kTotalSteps; };
  EXPECT_TRUE(agent_->wait_status(finished, kTrainTimeout)) << describe(agent_->status());
  EXPECT_GE(kTotalSteps, at + 1000) << "the restart came too late to show training going on";
  EXPECT_EQ(agent_->status().train_sim_interruptions, 1u);
  EXPECT_TRUE(log_->contains("is back")) << log_->text();
}

// One try at killing the evaluation sim inside an evaluation of `episodes`
// episodes: what the evaluation answered, the reference it is held to, and
// whether the take-down landed inside it (the agent counted it).
struct EvaluationTry {
  opac::Evaluate::Response reference, during;
  bool landed = false;
};

EvaluationTry evaluate_losing_the_sim(AgentClient& agent, uint32_t episodes) {
  EvaluationTry t;
  t.reference = agent.evaluate(episodes);
  if (!t.reference.success) {
    ADD_FAILURE() << "the reference evaluation failed: " << t.reference.message;
    return t;
  }
  const uint64_t before = agent.fresh_status().eval_sim_interruptions;

  // Kill the evaluation sim a few steps into an episode of the evaluation.
  SimTakedown sim("/eval/sim");
  // The first message is the sim's latched last one, the end of the
  // reference evaluation: only a later episode is the evaluation under way.
  int64_t latched_episode = -1;
  std::atomic<bool> deep_enough{false};
  ros::Subscriber watch = ros::NodeHandle().subscribe<opac::Observation>(
      "/eval/observation", 100, [&](const opac::Observation::ConstPtr& m) {
        if (latched_episode < 0) latched_episode = m->episode;
        deep_enough = deep_enough || (m->episode > latched_episode && m->step >= 5);
      });
  if (!wait_for([&] { return latched_episode >= 0; }, 30.0)) {
    ADD_FAILURE() << "cannot watch /eval/observation";
    return t;
  }
  std::atomic<bool> answered{false};
  std::thread call([&] {
    t.during = agent.evaluate(episodes);
    answered = true;
  });
  EXPECT_TRUE(wait_for([&] { return deep_enough.load() || answered.load(); }, 60.0)) << "the evaluation did not start";
  if (!answered.load()) {
    sim.take_down_and_await_respawn();
    EXPECT_TRUE(wait_for([&] { return answered.load(); }, 60.0)) << "the evaluation did not answer after the kill";
  }
  call.join();
  t.landed = agent.fresh_status().eval_sim_interruptions > before;
  if (!t.landed && t.during.success) {
    // The take-down came after the evaluation's last step (or was not
    // made): an evaluation between the tries brings the new sim in, and
    // still answers what the reference answered.
    const opac::Evaluate::Response again = agent.evaluate(episodes);
    EXPECT_TRUE(again.success) << again.message;
    EXPECT_TRUE(bitwise_equal(again.returns, t.reference.returns));
  }
  return t;
}

TEST_F(SimRestart, EvaluationSimRestart) {
  ASSERT_EQ(agent_->fresh_status().step, kTotalSteps) << "needs TrainingSimRestart";
  // The evaluation and the test's watch run in different processes (and a
  // nodelet sim steps in microseconds), so a take-down can come after the
  // evaluation's last step. Such a try shows nothing and is made again, with
  // twice the episodes; a try whose take-down landed is the one held to the
  // reference.
  uint32_t episodes = kEvalEpisodes;
  for (int attempt = 1; attempt <= kEvalAttempts; ++attempt, episodes *= 2) {
    const EvaluationTry t = evaluate_losing_the_sim(*agent_, episodes);
    if (HasFailure()) return;
    if (!t.landed) {
      uint64_t steps = 0;
      for (uint32_t n : t.reference.lengths) steps += n;
      std::printf("try %d: the take-down came after the evaluation of %u episodes (%llu steps); again\n", attempt,
                  episodes, static_cast<unsigned long long>(steps));
      continue;
    }
    ASSERT_TRUE(t.during.success) << t.during.message;
    EXPECT_TRUE(bitwise_equal(t.during.returns, t.reference.returns))
        << describe(t.during.returns) << " vs " << describe(t.reference.returns);
    EXPECT_EQ(t.during.lengths, t.reference.lengths);
    return;
  }
  FAIL() << "in " << kEvalAttempts << " tries no take-down of the evaluation sim landed inside an evaluation";
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_agent_sim_restart");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
