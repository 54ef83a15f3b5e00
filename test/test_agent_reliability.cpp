// rostest (test/agent_reliability.test): what others on the ROS network can
// and cannot do to a training run.
//
//   ObservationChecks  the test node is a sim of its own; RosEnvironment takes
//                      only the next step of the current episode, with
//                      obs_dim finite values, and counts what it refuses
//   SimIdentity        the node a sim names in its task info (~sim_node: the
//                      sim's own, or as a nodelet its manager's) is the
//                      publisher of its observations
//   StrangersLeaveTrainingAlone
//                      /attacked trains while forged observations arrive on
//                      its sims' topics and 200 service calls and status
//                      subscriptions come from several clients at once;
//                      every call is answered, and its run is bit for bit
//                      the run of /quiet, which nobody touched
#include <gtest/gtest.h>
#include <opac/GetTaskInfo.h>
#include <opac/Observation.h>
#include <opac/Reset.h>
#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <std_msgs/Float64MultiArray.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "agent_client.hpp"
#include "opac/ros/ros_environment.hpp"
#include "ros_test_support.hpp"

namespace fs = std::filesystem;

namespace {

using opac_test::AgentClient;
using opac_test::bitwise_equal;
using opac_test::describe;
using opac_test::wait_for;

constexpr double kTimeout = 30.0;
constexpr double kTrainTimeout = 150.0;
constexpr uint64_t kTotalSteps = 2500;  // as agent_reliability.test sets it
constexpr int kCalls = 200;
constexpr int kClients = 4;
constexpr int kTransportAttempts = 3;  // tries at a call whose transport failed

// ===========================================================================
// A sim of the test's own, on its own callback queue and thread: every
// command is answered with the scripted observations of that step.
// ===========================================================================
class ScriptedSim {
 public:
  static constexpr int kObsDim = 3;

  explicit ScriptedSim(const std::string& ns) : nh_(ns) {
    nh_.setCallbackQueue(&queue_);
    observation_pub_ = nh_.advertise<opac::Observation>("observation", 16);
    command_sub_ = nh_.subscribe("command", 16, &ScriptedSim::on_command, this);
    info_srv_ = nh_.advertiseService("get_task_info", &ScriptedSim::on_info, this);
    reset_srv_ = nh_.advertiseService("reset", &ScriptedSim::on_reset, this);
    spinner_ = std::make_unique<ros::AsyncSpinner>(1, &queue_);
    spinner_->start();
  }

  // A message of the current episode at `step` with `values`.
  opac::Observation make(uint32_t step, std::vector<double> values, double reward = 0.5) const {
    opac::Observation o;
    o.episode = episode_;
    o.step = step;
    o.observation = std::move(values);
    o.reward = reward;
    return o;
  }
  // What the next command is answered with, in this order.
  void script(std::vector<opac::Observation> messages) {
    std::lock_guard<std::mutex> lock(mutex_);
    script_ = std::move(messages);
  }
  void set_reset_observation(std::vector<double> v) {
    std::lock_guard<std::mutex> lock(mutex_);
    reset_observation_ = std::move(v);
  }

 private:
  bool on_info(opac::GetTaskInfo::Request&, opac::GetTaskInfo::Response& res) {
    res.success = true;
    res.task = "scripted";
    res.obs_dim = kObsDim;
    res.act_dim = 1;
    res.ctrl_low = {-1};
    res.ctrl_high = {1};
    res.dt = 0.01;
    res.episode_limit = 100;
    res.mode = "lockstep";
    res.node = ros::this_node::getName();
    return true;
  }
  bool on_reset(opac::Reset::Request&, opac::Reset::Response& res) {
    std::lock_guard<std::mutex> lock(mutex_);
    ++episode_;
    res.success = true;
    res.observation.episode = episode_;
    res.observation.observation = reset_observation_;
    return true;
  }
  void on_command(const std_msgs::Float64MultiArray::ConstPtr&) {
    std::vector<opac::Observation> messages;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      messages.swap(script_);
    }
    for (const auto& m : messages) observation_pub_.publish(m);
  }

  ros::NodeHandle nh_;
  ros::CallbackQueue queue_;
  ros::Publisher observation_pub_;
  ros::Subscriber command_sub_;
  ros::ServiceServer info_srv_, reset_srv_;
  std::unique_ptr<ros::AsyncSpinner> spinner_;
  std::mutex mutex_;
  std::vector<opac::Observation> script_;
  std::vector<double> reset_observation_ = std::vector<double>(kObsDim, 0.0);
  uint32_t episode_ = 0;
};

TEST(ObservationChecks, OnlyTheNextStepOfTheSimsEpisodeWithFiniteValuesIsTaken) {
  ScriptedSim sim("scripted");
  opac::RosEnvironment env(ros::NodeHandle(), "scripted", kTimeout);
  EXPECT_EQ(env.info().name, "scripted");
  env.reset(1);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();

  opac::Observation wrong_episode = sim.make(1, {9, 9, 9});
  wrong_episode.episode += 5;
  opac::Observation both_flags = sim.make(1, {8, 8, 8});
  both_flags.terminal = both_flags.truncated = true;
  sim.script({
      sim.make(1, {1, 2}),           // two values, the task has three
      sim.make(1, {1, nan, 3}),      // NaN
      sim.make(1, {1, 2, 3}, inf),   // infinite reward
      both_flags,                    // terminal and truncated at once
      sim.make(4, {7, 7, 7}),        // a step ahead
      wrong_episode,                 // an episode that has not started
      sim.make(1, {0.1, 0.2, 0.3}),  // the answer
  });
  const opac::StepResult r = env.step({0.0});
  EXPECT_EQ(env.observation(), (std::vector<double>{0.1, 0.2, 0.3}));
  EXPECT_EQ(r.reward, 0.5);
  EXPECT_FALSE(r.done());
  const opac::RejectedObservations refused = env.rejected();
  EXPECT_EQ(refused.bad_size, 1u);
  EXPECT_EQ(refused.non_finite, 3u);
  EXPECT_EQ(refused.out_of_sequence, 2u);
  EXPECT_EQ(refused.wrong_publisher, 0u);
  EXPECT_EQ(refused.total(), 6u);

  // Step 1 again (a late copy) is not taken as step 2.
  sim.script({sim.make(1, {5, 5, 5}), sim.make(2, {0.4, 0.5, 0.6})});
  env.step({0.0});
  EXPECT_EQ(env.observation(), (std::vector<double>{0.4, 0.5, 0.6}));

  // A first observation with NaN is refused by reset().
  sim.set_reset_observation({0, nan, 0});
  EXPECT_THROW(env.reset(2), std::runtime_error);
}

// ===========================================================================
// The sim's name: what RosEnvironment accepts observations from.
// ===========================================================================
TEST(SimIdentity, TheSimNamesTheNodeItsObservationsComeFrom) {
  const std::string expected = ros::NodeHandle("~").param<std::string>("sim_node", "");
  ASSERT_FALSE(expected.empty()) << "agent_reliability.test gives the test ~sim_node";
  opac::GetTaskInfo info;
  ASSERT_TRUE(ros::service::waitForService("/quiet_train/get_task_info", ros::Duration(kTimeout)));
  ASSERT_TRUE(ros::service::call("/quiet_train/get_task_info", info));
  EXPECT_EQ(info.response.node, expected);

  // The latched last observation comes at once, named after its publisher.
  std::string publisher;
  const boost::function<void(const ros::MessageEvent<opac::Observation const>&)> on_observation =
      [&](const ros::MessageEvent<opac::Observation const>& e) { publisher = e.getPublisherName(); };
  ros::Subscriber sub = ros::NodeHandle().subscribe<opac::Observation>("/quiet_train/observation", 1, on_observation);
  ASSERT_TRUE(wait_for([&] { return !publisher.empty(); }, kTimeout)) << "no observation on /quiet_train";
  EXPECT_EQ(publisher, info.response.node);
}

// ===========================================================================
// Strangers: forged observations and a crowd of service callers.
// ===========================================================================

// Publishes forged observations on `topic` until stopped: each a copy of the
// sim's last observation advanced to the next step with other values, NaN
// or the wrong size (what a rogue node, or a bad second sim, would send).
class ForgedObservations {
 public:
  explicit ForgedObservations(const std::string& ns) : nh_(ns) {
    nh_.setCallbackQueue(&queue_);
    pub_ = nh_.advertise<opac::Observation>("observation", 100);
    sub_ = nh_.subscribe("observation", 10, &ForgedObservations::on_observation, this);
    thread_ = std::thread([this] { run(); });
  }
  ~ForgedObservations() {
    stop_ = true;
    thread_.join();
  }
  uint64_t sent() const { return sent_.load(); }

 private:
  // The sim's own observations (not the forgeries coming back).
  void on_observation(const ros::MessageEvent<opac::Observation const>& event) {
    if (event.getPublisherName() == ros::this_node::getName()) return;
    std::lock_guard<std::mutex> lock(mutex_);
    last_ = *event.getConstMessage();
    seen_ = true;
  }

  void run() {
    // About a thousand a second: a broken or hostile node, not a benchmark.
    ros::WallRate rate(1000.0);
    for (uint64_t k = 0; !stop_ && ros::ok(); ++k, rate.sleep()) {
      queue_.callAvailable();
      opac::Observation forged;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (!seen_) continue;
        forged = last_;
      }
      forged.step += 1;
      for (double& x : forged.observation) x = 1000.0 + static_cast<double>(k);
      if (k % 3 == 1) forged.observation[0] = std::numeric_limits<double>::quiet_NaN();
      if (k % 3 == 2) forged.observation.push_back(1.0);
      forged.reward = 1e6;
      pub_.publish(forged);
      sent_.fetch_add(1);
    }
  }

  ros::NodeHandle nh_;
  ros::CallbackQueue queue_;
  ros::Publisher pub_;
  ros::Subscriber sub_;
  std::mutex mutex_;
  opac::Observation last_;
  bool seen_ = false;
  std::atomic<bool> stop_{false};
  std::atomic<uint64_t> sent_{0};
  std::thread thread_;
};

struct LoadResult {
  std::atomic<int> calls{0};
  std::atomic<int> answered{0};
  std::atomic<int> during_training{0};
  std::atomic<int> transport_retries{0};  // calls made again: they had not reached the agent
  std::mutex mutex;
  std::vector<std::string> failures;
};

// One client of the crowd: its own node handle and queue; call k of the
// crowd is an evaluation, a checkpoint save or a status subscription.
void crowd_client(int client, const std::string& ns, const std::atomic<bool>& training, LoadResult& out) {
  ros::CallbackQueue queue;
  ros::NodeHandle nh(ns);
  nh.setCallbackQueue(&queue);
  ros::ServiceClient evaluate = nh.serviceClient<opac::Evaluate>("evaluate");
  ros::ServiceClient save = nh.serviceClient<opac::SaveCheckpoint>("save_checkpoint");
  auto fail = [&](const std::string& what) {
    std::lock_guard<std::mutex> lock(out.mutex);
    out.failures.push_back(what);
  };
  // A call that never reached the agent (roscpp's lookup of the service at
  // the master, or its connection, failed: call() is false with no answer)
  // is made again once the service is found, a few times; the agent's own
  // answers are never retried, and the retries are counted.
  auto call = [&](ros::ServiceClient& c, auto& srv) {
    for (int attempt = 0; attempt < kTransportAttempts; ++attempt) {
      if (c.call(srv)) return true;
      out.transport_retries.fetch_add(1);
      c.waitForExistence(ros::Duration(kTimeout));
    }
    return false;
  };
  for (int k = client; k < kCalls; k += kClients) {
    out.calls.fetch_add(1);
    const bool while_training = training.load();
    bool ok = false;
    if (k % 3 == 0) {
      opac::Evaluate srv;
      srv.request.episodes = 1;
      ok = call(evaluate, srv) && srv.response.success && srv.response.returns.size() == 1;
      if (!ok) fail("evaluate #" + std::to_string(k) + ": " + srv.response.message);
    } else if (k % 3 == 1) {
      opac::SaveCheckpoint srv;
      srv.request.path = "crowd/client" + std::to_string(client) + "_" + std::to_string(k) + ".bin";
      ok = call(save, srv) && srv.response.success;
      if (!ok) fail("save #" + std::to_string(k) + ": " + srv.response.message);
    } else {
      std::atomic<bool> got{false};
      ros::Subscriber sub = nh.subscribe<opac::Status>("status", 1, [&](const opac::Status::ConstPtr&) { got = true; });
      const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(kTimeout);
      while (!got && ros::WallTime::now() < end && ros::ok()) queue.callAvailable(ros::WallDuration(0.01));
      ok = got;
      if (!ok) fail("status subscription #" + std::to_string(k) + " got no message");
    }
    if (ok) out.answered.fetch_add(1);
    if (ok && while_training) out.during_training.fetch_add(1);
  }
}

// The columns of a run's csv file that hold neither the wall time nor the
// machine's load (the run's own, not the training's).
std::vector<std::string> rows_without_wall_time(const std::string& path) {
  auto split = [](const std::string& line) {
    std::vector<std::string> cells;
    std::stringstream in(line);
    for (std::string cell; std::getline(in, cell, ',');) cells.push_back(cell);
    return cells;
  };
  std::ifstream in(path);
  std::vector<std::string> rows;
  std::string header;
  if (!std::getline(in, header)) return rows;
  const std::vector<std::string> names = split(header);
  for (std::string line; std::getline(in, line);) {
    const std::vector<std::string> cells = split(line);
    std::string kept;
    for (size_t k = 0; k < cells.size(); ++k) {
      if (k < names.size() && (names[k] == "wall_s" || names[k] == "load_per_core")) continue;
      kept += (kept.empty() ? "" : ",") + cells[k];
    }
    rows.push_back(kept);
  }
  return rows;
}

TEST(StrangersLeaveTrainingAlone, ForgedObservationsAndACrowdOfCallersChangeNothing) {
  ros::NodeHandle pnh("~");
  std::string log_root;
  ASSERT_TRUE(pnh.getParam("log_root", log_root));
  AgentClient quiet("/quiet"), attacked("/attacked");
  ASSERT_TRUE(quiet.connect());
  ASSERT_TRUE(attacked.connect());

  ForgedObservations forged_train("/attacked_train"), forged_eval("/attacked_eval");
  ASSERT_TRUE(quiet.train(0).success);
  ASSERT_TRUE(attacked.train(0).success);
  std::atomic<bool> training{true};
  LoadResult load;
  std::vector<std::thread> crowd;
  for (int c = 0; c < kClients; ++c) crowd.emplace_back(crowd_client, c, "/attacked", std::cref(training), std::ref(load));

  const auto finished = [](const opac::Status& s) { return !s.training && s.step == kTotalSteps; };
  EXPECT_TRUE(attacked.wait_status(finished, kTrainTimeout)) << describe(attacked.status());
  training = false;
  EXPECT_TRUE(quiet.wait_status(finished, kTrainTimeout)) << describe(quiet.status());
  for (auto& t : crowd) t.join();

  // Every call answered, a good part of them while training ran.
  EXPECT_EQ(load.calls.load(), kCalls);
  EXPECT_EQ(load.answered.load(), kCalls) << load.transport_retries.load() << " transport retries";
  // A retry is roscpp's hiccup on a loaded machine, not the agent's: rare.
  EXPECT_LE(load.transport_retries.load(), kCalls / 20);
  for (const auto& f : load.failures) ADD_FAILURE() << f;
  EXPECT_GT(load.during_training.load(), 0);
  int saved = 0;
  for (const auto& e : fs::directory_iterator(log_root + "/attacked/crowd")) saved += e.path().extension() == ".bin";
  EXPECT_EQ(saved, (kCalls + 1) / 3);

  // The forgeries were sent, refused and counted.
  EXPECT_GT(forged_train.sent(), 100u);
  EXPECT_GT(forged_eval.sent(), 10u);
  const opac::Status a = attacked.fresh_status(), q = quiet.fresh_status();
  // Forgeries reach the agent and are refused. Not all of them arrive: at
  // 1,000 a second a loaded machine lets the publisher's queue overflow, and
  // ROS drops the oldest, so the bound is a count, not a share.
  EXPECT_GE(a.rejected_observations, 50u) << forged_train.sent() << " sent";
  EXPECT_LE(a.rejected_observations, forged_train.sent() + forged_eval.sent());
  EXPECT_EQ(q.rejected_observations, 0u);

  // The two runs are the same run.
  EXPECT_EQ(a.updates, q.updates);
  EXPECT_EQ(a.last_episode_return, q.last_episode_return);
  for (const char* file : {"episodes.csv", "eval.csv", "values.csv"}) {
    SCOPED_TRACE(file);
    const auto x = rows_without_wall_time(log_root + "/attacked/" + file);
    const auto y = rows_without_wall_time(log_root + "/quiet/" + file);
    EXPECT_FALSE(x.empty());
    EXPECT_EQ(x, y);
  }
  const opac::Evaluate::Response ea = attacked.evaluate(3), eq = quiet.evaluate(3);
  EXPECT_TRUE(bitwise_equal(ea.returns, eq.returns)) << describe(ea.returns) << " vs " << describe(eq.returns);
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_agent_reliability");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
