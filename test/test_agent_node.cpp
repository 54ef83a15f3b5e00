// rostest of the opac_agent node: its services (/opac/train, evaluate,
// save_checkpoint, load_checkpoint) and its status topic, over real
// lockstep sims. test/agent_node.test starts the nodes:
//
//   /opac         inverted_pendulum, opac_mean, seed 0 (sims train/, eval/)
//   /opac2        the same configuration, never trained (sims train2/, eval2/)
//   /opac_hopper  hopper (sims train_hopper/, eval_hopper/)
//
// all with 64-64 networks, batch 64, 500 random steps, an evaluation of 3
// episodes every 1000 steps and total_steps 3000.
//
// The cases run in the order written and build on each other: /opac trains
// 2000 steps once, and the later cases evaluate, save and load that state.
// Each case waits on conditions (status messages, service answers) with a
// timeout, never on fixed sleeps.
#include <gtest/gtest.h>
#include <opac/Evaluate.h>
#include <opac/LoadCheckpoint.h>
#include <opac/SaveCheckpoint.h>
#include <opac/Status.h>
#include <opac/Train.h>
#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <stdlib.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "agent_client.hpp"
#include "ros_test_support.hpp"

namespace fs = std::filesystem;

namespace {

using opac_test::AgentClient;
using opac_test::bitwise_equal;
using opac_test::check_evaluation;
using opac_test::describe;
using opac_test::expect_same_episodes;
using opac_test::read_bytes;
using opac_test::write_bytes;
using opac_test::read_eval_csv;
using opac_test::wait_for;

constexpr double kTimeout = opac_test::kAgentTimeout;
constexpr double kTrainTimeout = 180.0;   // wall seconds for a training run of this file
constexpr uint64_t kTotalSteps = 3000;    // as agent_node.test sets them
constexpr uint64_t kRandomSteps = 500;
constexpr uint64_t kEvalInterval = 1000;

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

// ===========================================================================
// The state the cases share (they run in order).
// ===========================================================================
struct Shared {
  std::unique_ptr<AgentClient> agent, fresh, hopper;
  std::string log_root;        // agent_node.test's log folders
  std::string dir;             // the agents' shared checkpoint folder (~checkpoint_dir)
  std::string checkpoint;      // /opac at step 2000, written by SaveCheckpoint
  std::vector<double> untrained;    // evaluate(5) of /opac at step 0
  std::vector<double> reference;    // evaluate(5) of /opac at step 2000
  std::vector<uint32_t> reference_lengths;
};
Shared* g = nullptr;

class AgentNodeTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (g != nullptr) return;
    g = new Shared;
    ros::NodeHandle pnh("~");
    pnh.param<std::string>("log_root", g->log_root, "");
    pnh.param<std::string>("checkpoint_dir", g->dir, "");
    g->agent = std::make_unique<AgentClient>("/opac");
    g->fresh = std::make_unique<AgentClient>("/opac2");
    g->hopper = std::make_unique<AgentClient>("/opac_hopper");
  }

  void SetUp() override {
    ASSERT_FALSE(g->dir.empty()) << "agent_node.test gives the test ~checkpoint_dir";
    ASSERT_FALSE(g->log_root.empty()) << "agent_node.test gives the test ~log_root";
    for (AgentClient* a : {g->agent.get(), g->fresh.get(), g->hopper.get()}) {
      ASSERT_TRUE(a->connect()) << "the agent in " << a->ns() << " did not come up";
    }
  }
};

// ---------------------------------------------------------------------------
// Before any training: the status names the task and preset, and two agents
// of the same configuration and seed evaluate identically.
// ---------------------------------------------------------------------------
TEST_F(AgentNodeTest, StatusNamesTaskAndPreset) {
  const opac::Status s = g->agent->fresh_status();
  EXPECT_EQ(s.task, "inverted_pendulum");
  EXPECT_EQ(s.preset, "opac_mean");
  EXPECT_FALSE(s.training);
  EXPECT_EQ(s.state, "idle");
  EXPECT_EQ(s.step, 0u);
  EXPECT_EQ(s.total_steps, kTotalSteps);
  EXPECT_EQ(s.percent, 0.0);
  EXPECT_EQ(s.updates, 0u);
  EXPECT_EQ(s.last_evaluation_step, 0u);

  const opac::Status h = g->hopper->fresh_status();
  EXPECT_EQ(h.task, "hopper");
  EXPECT_EQ(h.preset, "opac_mean");
  EXPECT_EQ(h.step, 0u);

  const opac::Status f = g->fresh->fresh_status();
  EXPECT_EQ(f.task, "inverted_pendulum");
  EXPECT_EQ(f.step, 0u);
}

TEST_F(AgentNodeTest, UntrainedAgentsOfOneSeedEvaluateIdentically) {
  const opac::Evaluate::Response a = g->agent->evaluate(5);
  ASSERT_NO_FATAL_FAILURE(check_evaluation(a, 5));
  const opac::Evaluate::Response b = g->fresh->evaluate(5);
  ASSERT_NO_FATAL_FAILURE(check_evaluation(b, 5));
  expect_same_episodes(a, b);
  g->untrained = a.returns;
}

// ---------------------------------------------------------------------------
// Training: one run of 2000 steps; requests during it are refused.
// ---------------------------------------------------------------------------
TEST_F(AgentNodeTest, TrainRunsAndRefusesRequestsWhileTraining) {
  const opac::Train::Response too_many = g->agent->train(kTotalSteps + 1);
  EXPECT_FALSE(too_many.success);
  EXPECT_TRUE(contains(too_many.message, "exceeds")) << too_many.message;

  const opac::Train::Response first = g->agent->train(2000);
  ASSERT_TRUE(first.success) << first.message;
  EXPECT_TRUE(contains(first.message, "2000")) << first.message;

  // 2000 steps (1500 of them with a gradient update) take far longer than
  // these calls: the run is still going on.
  const opac::Train::Response second = g->agent->train(100);
  EXPECT_FALSE(second.success) << second.message;
  EXPECT_TRUE(contains(second.message, "already training")) << second.message;
  const opac::LoadCheckpoint::Response load = g->agent->load(g->dir + "/missing.bin");
  EXPECT_FALSE(load.success);
  EXPECT_TRUE(contains(load.message, "training")) << load.message;
  EXPECT_TRUE(contains(load.message, "call /opac/pause first")) << load.message;

  EXPECT_TRUE(g->agent->wait_status([](const opac::Status& s) { return s.training && s.state == "training"; }))
      << describe(g->agent->status());
  // Evaluations run beside training, on the evaluation sim.
  const opac::Evaluate::Response during = g->agent->evaluate(1);
  EXPECT_NO_FATAL_FAILURE(check_evaluation(during, 1));

  ASSERT_TRUE(g->agent->wait_status([](const opac::Status& s) { return !s.training && s.step == 2000; },
                                    kTrainTimeout))
      << describe(g->agent->status());
  const opac::Status s = g->agent->status();
  EXPECT_EQ(s.state, "idle");
  EXPECT_EQ(s.total_steps, kTotalSteps);
  EXPECT_NEAR(s.percent, 100.0 * 2000 / kTotalSteps, 1e-9);
  EXPECT_GT(s.episode, 0u);
  // Updates from step random_steps on, one per step.
  EXPECT_GE(s.updates, 2000 - kRandomSteps);
  EXPECT_LE(s.updates, 2000 - kRandomSteps + 1);
  EXPECT_EQ(s.last_evaluation_step, 2000u);
  EXPECT_TRUE(std::isfinite(s.critic_loss));
  EXPECT_TRUE(std::isfinite(s.actor_loss));
  EXPECT_GT(s.alpha, 0.0);

  // The periodic evaluations were logged, at every eval_interval.
  const auto rows = read_eval_csv(g->log_root + "/opac_agent/eval.csv");
  ASSERT_EQ(rows.size(), 2u) << g->log_root + "/opac_agent/eval.csv";
  EXPECT_EQ(rows[0].first, kEvalInterval);
  EXPECT_EQ(rows[1].first, 2 * kEvalInterval);
  EXPECT_NEAR(rows[1].second, s.last_evaluation_mean, 1e-6 * std::max(1.0, s.last_evaluation_mean));  // 10 digits
  EXPECT_TRUE(fs::exists(g->log_root + "/opac_agent/config.yaml"));
  EXPECT_TRUE(fs::exists(g->log_root + "/opac_agent/episodes.csv"));
}

// ---------------------------------------------------------------------------
// Evaluation.
// ---------------------------------------------------------------------------
TEST_F(AgentNodeTest, EvaluateGivesReturnsLengthsMeanAndStd) {
  const opac::Evaluate::Response r = g->agent->evaluate(4);
  ASSERT_NO_FATAL_FAILURE(check_evaluation(r, 4));
}

TEST_F(AgentNodeTest, EvaluateRefusesZeroOrTooManyEpisodes) {
  const opac::Evaluate::Response zero = g->agent->evaluate(0);
  EXPECT_FALSE(zero.success);
  EXPECT_TRUE(zero.returns.empty());
  EXPECT_FALSE(zero.message.empty());
  const opac::Evaluate::Response huge = g->agent->evaluate(1000000);
  EXPECT_FALSE(huge.success);
  EXPECT_TRUE(huge.returns.empty());
  // The node is still up.
  EXPECT_NO_FATAL_FAILURE(check_evaluation(g->agent->evaluate(1), 1));
}

TEST_F(AgentNodeTest, EvaluationIsDeterministic) {
  const opac::Evaluate::Response a = g->agent->evaluate(5);
  ASSERT_NO_FATAL_FAILURE(check_evaluation(a, 5));
  const opac::Evaluate::Response b = g->agent->evaluate(5);
  ASSERT_NO_FATAL_FAILURE(check_evaluation(b, 5));
  expect_same_episodes(a, b);
  EXPECT_EQ(a.mean, b.mean);
  EXPECT_EQ(a.std, b.std);
  g->reference = a.returns;
  g->reference_lengths = a.lengths;
  // The training changed the policy (else the checkpoint cases below would
  // prove nothing).
  ASSERT_FALSE(g->untrained.empty());
  EXPECT_FALSE(bitwise_equal(g->untrained, g->reference))
      << "untrained " << describe(g->untrained) << " vs trained " << describe(g->reference);
}

// ---------------------------------------------------------------------------
// Checkpoints.
// ---------------------------------------------------------------------------
TEST_F(AgentNodeTest, SaveCheckpointWritesTheFile) {
  const std::string path = g->dir + "/step2000.bin";
  const opac::SaveCheckpoint::Response r = g->agent->save(path);
  ASSERT_TRUE(r.success) << r.message;
  EXPECT_EQ(r.path, path);
  EXPECT_TRUE(contains(r.message, "2000")) << r.message;
  ASSERT_TRUE(fs::exists(path));
  EXPECT_GT(fs::file_size(path), 0u);
  g->checkpoint = path;

  // With the replay buffer (2000 transitions) the file is larger.
  const std::string with_buffer = g->dir + "/step2000_buffer.bin";
  const opac::SaveCheckpoint::Response b = g->agent->save(with_buffer, true);
  ASSERT_TRUE(b.success) << b.message;
  ASSERT_TRUE(fs::exists(with_buffer));
  EXPECT_GT(fs::file_size(with_buffer), fs::file_size(path));

  // An empty path: the run's default location in its log_dir.
  const opac::SaveCheckpoint::Response d = g->agent->save("");
  ASSERT_TRUE(d.success) << d.message;
  EXPECT_EQ(d.path, g->log_root + "/opac_agent/checkpoint.bin");
  EXPECT_TRUE(fs::exists(d.path)) << d.path;
}

TEST_F(AgentNodeTest, SaveToAnUnwritablePathFailsAndTheNodeStaysUp) {
  const opac::SaveCheckpoint::Response r = g->agent->save("/nonexistent/x.bin");
  EXPECT_FALSE(r.success);
  EXPECT_TRUE(contains(r.message, "outside the checkpoint folder")) << r.message;
  EXPECT_FALSE(fs::exists("/nonexistent/x.bin"));
  // The node still answers, with the same policy.
  const opac::Evaluate::Response e = g->agent->evaluate(5);
  ASSERT_NO_FATAL_FAILURE(check_evaluation(e, 5));
  EXPECT_TRUE(bitwise_equal(e.returns, g->reference)) << describe(e.returns) << " vs " << describe(g->reference);
}

TEST_F(AgentNodeTest, ServicesServeOnlyTheCheckpointFolder) {
  // A user's file outside the folder: neither overwritten nor read.
  const std::string outside = g->log_root + "/user_file.txt";
  { std::ofstream(outside) << "precious"; }
  for (const std::string& path : {outside, std::string("../user_file.txt"), std::string("sub/../../user_file.txt")}) {
    const opac::SaveCheckpoint::Response s = g->agent->save(path);
    EXPECT_FALSE(s.success) << path;
    EXPECT_TRUE(contains(s.message, "outside the checkpoint folder")) << s.message;
    const opac::LoadCheckpoint::Response l = g->agent->load(path);
    EXPECT_FALSE(l.success) << path;
    EXPECT_TRUE(contains(l.message, "outside the checkpoint folder")) << l.message;
  }
  EXPECT_FALSE(g->agent->load("/etc/passwd").success);
  // A symlink inside that leads out.
  const std::string link = g->dir + "/link_out.bin";
  fs::remove(link);
  fs::create_symlink(outside, link);
  EXPECT_FALSE(g->agent->save("link_out.bin").success);
  EXPECT_FALSE(g->agent->load("link_out.bin").success);
  std::ifstream in(outside);
  EXPECT_EQ(std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>()), "precious");
  // A file inside that is not a checkpoint is not overwritten.
  { std::ofstream(g->dir + "/notes.txt") << "notes"; }
  const opac::SaveCheckpoint::Response n = g->agent->save("notes.txt");
  EXPECT_FALSE(n.success);
  EXPECT_TRUE(contains(n.message, "not an opac checkpoint")) << n.message;
  // A relative path resolves inside the folder.
  const opac::SaveCheckpoint::Response r = g->agent->save("relative/step.bin");
  ASSERT_TRUE(r.success) << r.message;
  EXPECT_EQ(r.path, fs::canonical(g->dir).string() + "/relative/step.bin");
  EXPECT_TRUE(fs::exists(g->dir + "/relative/step.bin"));
}

TEST_F(AgentNodeTest, LoadRefusesMissingEmptyGarbageAndTruncatedFiles) {
  ASSERT_FALSE(g->checkpoint.empty()) << "needs SaveCheckpointWritesTheFile";
  const std::string missing = g->dir + "/no_such_checkpoint.bin";
  const opac::LoadCheckpoint::Response m = g->agent->load(missing);
  EXPECT_FALSE(m.success);
  EXPECT_TRUE(contains(m.message, "no_such_checkpoint.bin")) << m.message;

  const opac::LoadCheckpoint::Response e = g->agent->load("");
  EXPECT_FALSE(e.success);
  EXPECT_FALSE(e.message.empty());

  const std::string garbage = g->dir + "/garbage.bin";
  std::vector<uint8_t> bytes(4096);
  for (size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<uint8_t>((i * 2654435761u) >> 13);
  write_bytes(garbage, bytes);
  const opac::LoadCheckpoint::Response gb = g->agent->load(garbage);
  EXPECT_FALSE(gb.success);
  EXPECT_FALSE(gb.message.empty());

  const std::vector<uint8_t> good = read_bytes(g->checkpoint);
  ASSERT_GT(good.size(), 100u);
  const std::string truncated = g->dir + "/truncated.bin";
  write_bytes(truncated, std::vector<uint8_t>(good.begin(), good.begin() + good.size() / 2));
  const opac::LoadCheckpoint::Response t = g->agent->load(truncated);
  EXPECT_FALSE(t.success);
  EXPECT_FALSE(t.message.empty());

  std::vector<uint8_t> flipped = good;
  flipped[flipped.size() / 2] ^= 0x10;
  const std::string corrupt = g->dir + "/corrupt.bin";
  write_bytes(corrupt, flipped);
  const opac::LoadCheckpoint::Response c = g->agent->load(corrupt);
  EXPECT_FALSE(c.success);
  EXPECT_FALSE(c.message.empty());

  // Nothing changed.
  EXPECT_TRUE(g->agent->wait_status([](const opac::Status&) { return true; }));
  EXPECT_EQ(g->agent->status().step, 2000u);
  const opac::Evaluate::Response after = g->agent->evaluate(5);
  ASSERT_NO_FATAL_FAILURE(check_evaluation(after, 5));
  EXPECT_TRUE(bitwise_equal(after.returns, g->reference));
}

TEST_F(AgentNodeTest, LoadRefusesACheckpointOfAnotherTask) {
  const std::string path = g->dir + "/hopper.bin";
  const opac::SaveCheckpoint::Response s = g->hopper->save(path);
  ASSERT_TRUE(s.success) << s.message;
  ASSERT_TRUE(fs::exists(path));

  const opac::LoadCheckpoint::Response r = g->agent->load(path);
  EXPECT_FALSE(r.success);
  EXPECT_TRUE(contains(r.message, "hopper")) << r.message;
  EXPECT_TRUE(contains(r.message, "inverted_pendulum")) << r.message;

  // Nothing changed.
  EXPECT_TRUE(g->agent->wait_status([](const opac::Status&) { return true; }));
  EXPECT_EQ(g->agent->status().step, 2000u);
  EXPECT_EQ(g->agent->status().task, "inverted_pendulum");
}

TEST_F(AgentNodeTest, FreshAgentLoadsTheCheckpointAndEvaluatesIdentically) {
  ASSERT_FALSE(g->checkpoint.empty()) << "needs SaveCheckpointWritesTheFile";
  ASSERT_FALSE(g->reference.empty()) << "needs EvaluationIsDeterministic";
  EXPECT_EQ(g->fresh->fresh_status().step, 0u);

  const opac::LoadCheckpoint::Response r = g->fresh->load(g->checkpoint);
  ASSERT_TRUE(r.success) << r.message;
  EXPECT_TRUE(g->fresh->wait_status([](const opac::Status& s) { return s.step == 2000; }))
      << describe(g->fresh->status());
  EXPECT_EQ(g->fresh->status().last_evaluation_step, 2000u);  // the evaluation history came along

  const opac::Evaluate::Response a = g->agent->evaluate(5);
  ASSERT_NO_FATAL_FAILURE(check_evaluation(a, 5));
  const opac::Evaluate::Response b = g->fresh->evaluate(5);
  ASSERT_NO_FATAL_FAILURE(check_evaluation(b, 5));
  expect_same_episodes(a, b);
  EXPECT_TRUE(bitwise_equal(b.returns, g->reference)) << describe(b.returns) << " vs " << describe(g->reference);
}

// ---------------------------------------------------------------------------
// Training to the end, then going back to the checkpoint.
// ---------------------------------------------------------------------------
TEST_F(AgentNodeTest, TrainToTheEndThenLoadTheCheckpointBack) {
  ASSERT_FALSE(g->checkpoint.empty()) << "needs SaveCheckpointWritesTheFile";
  ASSERT_FALSE(g->reference.empty()) << "needs EvaluationIsDeterministic";

  const opac::Train::Response r = g->agent->train(0);  // up to total_steps
  ASSERT_TRUE(r.success) << r.message;
  ASSERT_TRUE(g->agent->wait_status([](const opac::Status& s) { return !s.training && s.step == kTotalSteps; },
                                    kTrainTimeout))
      << describe(g->agent->status());
  EXPECT_EQ(g->agent->status().last_evaluation_step, kTotalSteps);
  EXPECT_EQ(g->agent->status().state, "finished");
  const opac::Train::Response done = g->agent->train(0);
  EXPECT_FALSE(done.success);
  EXPECT_TRUE(contains(done.message, "complete")) << done.message;

  const opac::LoadCheckpoint::Response l = g->agent->load(g->checkpoint);
  ASSERT_TRUE(l.success) << l.message;
  EXPECT_TRUE(contains(l.message, "2000")) << l.message;
  EXPECT_TRUE(g->agent->wait_status([](const opac::Status& s) { return s.step == 2000 && !s.training; }))
      << describe(g->agent->status());
  EXPECT_EQ(g->agent->status().last_evaluation_step, 2000u);
  EXPECT_EQ(g->agent->status().state, "idle");

  const opac::Evaluate::Response a = g->agent->evaluate(5);
  ASSERT_NO_FATAL_FAILURE(check_evaluation(a, 5));
  const opac::Evaluate::Response b = g->agent->evaluate(5);
  ASSERT_NO_FATAL_FAILURE(check_evaluation(b, 5));
  EXPECT_TRUE(bitwise_equal(a.returns, g->reference)) << describe(a.returns) << " vs " << describe(g->reference);
  EXPECT_TRUE(bitwise_equal(b.returns, g->reference)) << describe(b.returns) << " vs " << describe(g->reference);
  EXPECT_EQ(a.lengths, g->reference_lengths);

  // Training may go on from the loaded step.
  const opac::Train::Response again = g->agent->train(10);
  EXPECT_TRUE(again.success) << again.message;
  EXPECT_TRUE(g->agent->wait_status([](const opac::Status& s) { return !s.training && s.step == 2010; },
                                    kTrainTimeout))
      << describe(g->agent->status());
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_agent_node");
  ros::NodeHandle nh;
  const int result = RUN_ALL_TESTS();
  if (g != nullptr) {
    std::error_code ignored;
    if (!g->dir.empty()) fs::remove_all(g->dir, ignored);
    // The agents' logs stay for a failed run to be looked into.
    if (result == 0 && g->log_root.rfind("/tmp/opac_agent_test", 0) == 0) fs::remove_all(g->log_root, ignored);
  }
  delete g;
  return result;
}
