// The headless trainer binary (src/tools/opac_train.cpp), run as a child
// process on InvertedPendulum with small networks:
//
//   Signals     SIGINT and SIGTERM: the step in progress finishes, a final
//               checkpoint (with the replay buffer under --checkpoint-buffer)
//               holds the last step trained, the logs are flushed, exit 0
//               within 10 s
//   Resume      --steps below the checkpoint's step is a clear error that
//               writes nothing; at the checkpoint's step into a new folder it
//               writes its checkpoint and DONE there; a damaged newest
//               checkpoint falls back to the one before, saying so
//   Divergence  exit status 3, the message, the last good checkpoint kept
//   Precision   a run is bf16 (first layers and critic outputs in fp32)
//               where the CPU runs it, fp32 elsewhere; a resumed run keeps
//               its checkpoint's precision unless --set names one
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "opac/io/checkpoint_file.hpp"
#include "opac/nn/gemm_bf16.hpp"
#include "opac/training/run_defaults.hpp"
#include "opac/training/run_state.hpp"
#include "child_process.hpp"
#include "core_test_support.hpp"
#include "trainer_rig.hpp"

namespace opac {
namespace {

namespace fs = std::filesystem;
using opac_test::Child;
using opac_test::contains;
using opac_test::describe_status;
using opac_test::TempDir;

// opac_train with small, fast settings and `extra` options.
Child start_trainer(const std::vector<std::string>& extra) {
  std::vector<std::string> argv = {OPAC_TRAIN_BINARY, "--task",        "inverted_pendulum", "--threads",
                                   "1",               "--set",         "hidden=32,32",      "--set",
                                   "batch_size=32",   "--random-steps", "100",              "--eval-episodes",
                                   "2"};
  argv.insert(argv.end(), extra.begin(), extra.end());
  return Child::exec(argv);
}

// Runs opac_train to its end (at most 120 s); its wait status.
int run_trainer(const std::vector<std::string>& extra, std::string* output = nullptr) {
  Child child = start_trainer(extra);
  const std::optional<int> status = child.wait_exit(120);
  if (output != nullptr) *output = child.output();
  EXPECT_TRUE(status) << "opac_train did not end: " << child.output();
  return status.value_or(-1);
}

// The run state in a checkpoint file.
RunState state_in(const std::string& path) {
  const opac::LearnerConfig l = opac_test::small_learner();
  return decode_run_state(read_checkpoint_file(path), l.obs_dim, l.act_dim, ReplayBuffer::kDefaultCapacity);
}

// The number right after the first `prefix` in `text`.
std::optional<int64_t> number_after(const std::string& text, const std::string& prefix) {
  const auto at = text.find(prefix);
  if (at == std::string::npos) return std::nullopt;
  const auto begin = at + prefix.size();
  const auto end = text.find_first_not_of("0123456789", begin);
  if (end == begin) return std::nullopt;
  return std::stoll(text.substr(begin, end - begin));
}

TEST(Signals, SigintAndSigtermWriteAFinalCheckpointOfTheLastStepAndExitZero) {
  for (const int sig : {SIGINT, SIGTERM}) {
    const std::string name = sig == SIGINT ? "SIGINT" : "SIGTERM";
    SCOPED_TRACE(name);
    TempDir dir;
    Child child = start_trainer({"--steps", "1000000", "--eval-interval", "0", "--checkpoint-interval", "0",
                                 "--checkpoint-buffer", "--progress-interval", "0.05", "--output", dir.path()});
    // Learning has begun (past the 100 random steps).
    const auto line = child.wait_for_line(
        [](const std::string& l) { return l.rfind("step ", 0) == 0 && number_after(l, "step ").value_or(0) > 300; },
        60);
    ASSERT_TRUE(line) << child.output();
    child.signal(sig);
    const std::optional<int> status = child.wait_exit(10);
    ASSERT_TRUE(status) << "no exit within 10 s of " << name << ": " << child.output();
    ASSERT_TRUE(WIFEXITED(*status)) << describe_status(*status);
    EXPECT_EQ(WEXITSTATUS(*status), 0) << child.output();

    const std::optional<int64_t> last = number_after(child.output(), "stopped by " + name + " at step ");
    ASSERT_TRUE(last) << child.output();
    EXPECT_GT(*last, 300);
    const RunState s = state_in(dir.file("checkpoint.bin"));
    EXPECT_EQ(s.step, *last);
    ASSERT_TRUE(s.replay_buffer);
    EXPECT_EQ(s.replay_buffer->size(), static_cast<size_t>(*last));
    EXPECT_FALSE(fs::exists(dir.file("DONE")));
    EXPECT_TRUE(opac_test::temp_files(dir.path()).empty());
    // The logs are whole: every finished episode up to the last step.
    std::ifstream episodes(dir.file("episodes.csv"));
    std::string row, last_row;
    int rows = 0;
    while (std::getline(episodes, row)) {
      last_row = row;
      ++rows;
    }
    EXPECT_EQ(rows, s.episodes + 1);  // and the header
    EXPECT_LE(std::stoll(last_row.substr(0, last_row.find(','))), *last);
  }
}

class Resume : public ::testing::Test {
 protected:
  void SetUp() override {
    // A finished 300-step run with checkpoints at 100, 200, 300.
    ASSERT_EQ(run_trainer({"--steps", "300", "--eval-interval", "100", "--checkpoint-interval", "100", "--output",
                           dir_.file("a")}),
              0);
    ASSERT_EQ(state_in(dir_.file("a/checkpoint.bin")).step, 300);
    ASSERT_EQ(state_in(dir_.file("a/checkpoint.bin.1")).step, 200);
  }
  TempDir dir_;
};

TEST_F(Resume, StepsBelowTheCheckpointsStepIsAClearErrorThatWritesNothing) {
  std::string output;
  const int status = run_trainer({"--steps", "200", "--resume", dir_.file("a/checkpoint.bin"), "--output",
                                  dir_.file("b")},
                                 &output);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 2) << output;
  EXPECT_TRUE(contains(output, "--steps 200 is below the step of the checkpoint (300)")) << output;
  EXPECT_FALSE(fs::exists(dir_.file("b")));
}

TEST_F(Resume, AtTheCheckpointsStepIntoANewFolderWritesItsCheckpointAndDone) {
  std::string output;
  const int status = run_trainer({"--steps", "300", "--resume", dir_.file("a/checkpoint.bin"), "--output",
                                  dir_.file("new/folder")},
                                 &output);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << output;
  EXPECT_EQ(state_in(dir_.file("new/folder/checkpoint.bin")).step, 300);
  std::ifstream done(dir_.file("new/folder/DONE"));
  int64_t steps = 0;
  done >> steps;
  EXPECT_EQ(steps, 300);
}

TEST_F(Resume, ADamagedNewestCheckpointFallsBackToTheOneBeforeSayingSo) {
  const std::string path = dir_.file("a/checkpoint.bin");
  std::vector<uint8_t> bytes = opac_test::read_bytes(path);
  bytes[bytes.size() / 3] ^= 0x20;
  opac_test::write_bytes(path, bytes);
  std::string output;
  const int status = run_trainer({"--steps", "400", "--eval-interval", "100", "--checkpoint-interval", "100",
                                  "--resume", path, "--output", dir_.file("a")},
                                 &output);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << output;
  EXPECT_TRUE(contains(output, "skipped a damaged checkpoint: cannot load checkpoint '" + path + "'")) << output;
  EXPECT_TRUE(contains(output, "checksum")) << output;
  EXPECT_TRUE(contains(output, "resumed from " + path + ".1 at step 200")) << output;
  EXPECT_EQ(state_in(path).step, 400);
}

// The precision line of what opac_train --print-config (on the options of
// start_trainer and `extra`) prints to stdout, which Child does not keep.
std::string printed_precision(const std::vector<std::string>& extra) {
  std::string command = std::string("'") + OPAC_TRAIN_BINARY + "' --print-config --task inverted_pendulum --threads 1";
  for (const std::string& a : extra) command += " '" + a + "'";
  std::string output;
  FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return "popen failed";
  char buffer[4096];
  for (size_t n; (n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0;) output.append(buffer, n);
  EXPECT_EQ(::pclose(pipe), 0) << output;
  const auto at = output.find("  precision: ");
  EXPECT_NE(at, std::string::npos) << output;
  return at == std::string::npos ? "" : output.substr(at + 13, output.find('\n', at) - at - 13);
}

TEST(Precision, ARunIsBf16WithItsEdgesInFp32WhereTheCpuRunsItAndFp32Elsewhere) {
  const LearnerConfig c = run_learner_config("opac_mean", 17, 6);
  const bool bf16 = bf16::support().ok;
  const std::string expected = bf16 ? "bf16_fp32_edges" : "fp32";
  EXPECT_EQ(precision_name(c), expected);
  EXPECT_EQ(to_string(c.precision), bf16 ? "bf16" : "fp32");
  EXPECT_EQ(c.bf16_fp32_first_layer, bf16);
  EXPECT_EQ(c.bf16_fp32_critic_output, bf16);
  EXPECT_FALSE(c.bf16_fp32_actor_gradient);
  EXPECT_EQ(printed_precision({}), expected);
  EXPECT_EQ(printed_precision({"--set", "precision=fp32"}), "fp32");
  // One word holds the whole variant: no other line names the bf16 layers.
  std::string output;
  FILE* pipe = ::popen((std::string(OPAC_TRAIN_BINARY) + " --task inverted_pendulum --print-config 2>&1").c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  char buf[4096];
  for (size_t n; (n = std::fread(buf, 1, sizeof(buf), pipe)) > 0;) output.append(buf, n);
  ::pclose(pipe);
  EXPECT_FALSE(contains(output, "bf16_fp32_first_layer")) << output;
  EXPECT_FALSE(contains(output, "bf16_fp32_critic_output")) << output;
  // The presets themselves stay fp32 (the double learner cannot run bf16).
  const LearnerConfig preset = LearnerConfig::preset_config("opac_mean", 17, 6);
  EXPECT_EQ(preset.precision, Precision::kFp32);
  EXPECT_FALSE(preset.bf16_fp32_first_layer);
}

TEST(Precision, AResumedRunKeepsItsCheckpointsWholePrecisionVariantUnlessOneIsSet) {
  TempDir dir;
  ASSERT_EQ(run_trainer({"--steps", "150", "--set", "precision=fp32", "--checkpoint-interval", "150", "--output",
                         dir.file("fp32")}),
            0);
  const std::string fp32_checkpoint = dir.file("fp32/checkpoint.bin");
  LearnerConfig c = run_learner_config("opac_mean", 4, 1);
  resume_precision(fp32_checkpoint, c);
  EXPECT_EQ(precision_name(c), "fp32");
  EXPECT_EQ(printed_precision({"--resume", fp32_checkpoint}), "fp32");
  // A file that does not read leaves the configuration as it is (loading it says why).
  LearnerConfig untouched = run_learner_config("opac_mean", 4, 1);
  resume_precision(dir.file("none.bin"), untouched);
  EXPECT_EQ(precision_name(untouched), precision_name(run_learner_config("opac_mean", 4, 1)));
  if (!bf16::support().ok) GTEST_SKIP() << "the rest needs bf16: " << bf16::support().reason;
  EXPECT_EQ(printed_precision({"--resume", fp32_checkpoint, "--set", "precision=bf16"}), "bf16");
  // Every bf16 variant goes on as it began: plain bf16 does not become the
  // run default's bf16_fp32_edges, nor the edges plain bf16.
  for (const std::string variant : {"bf16", "bf16_fp32_edges", "bf16_fp32_first_layer", "bf16_fp32_critic_output"}) {
    SCOPED_TRACE(variant);
    const std::string run = dir.file(variant);
    ASSERT_EQ(run_trainer({"--steps", "150", "--set", "precision=" + variant, "--checkpoint-interval", "150",
                           "--output", run}),
              0);
    LearnerConfig resumed = run_learner_config("opac_mean", 4, 1);
    resume_precision(run + "/checkpoint.bin", resumed);
    EXPECT_EQ(precision_name(resumed), variant);
    EXPECT_EQ(printed_precision({"--resume", run + "/checkpoint.bin"}), variant);
    EXPECT_EQ(printed_precision({"--resume", run + "/checkpoint.bin", "--set", "precision=fp32"}), "fp32");
    // The checkpoint holds it (its learner settings), and so does config.yaml.
    EXPECT_EQ(precision_name(checkpoint_learner_config(state_in(run + "/checkpoint.bin"))), variant);
    std::ifstream yaml(run + "/config.yaml");
    std::stringstream text;
    text << yaml.rdbuf();
    EXPECT_TRUE(contains(text.str(), "  precision: " + variant + "\n")) << text.str();
  }
}

TEST(Precision, ALegacyCheckpointsSeparateLayerSettingsStillRead) {
  RunState s;
  s.preset = "opac_mean";
  s.learner_yaml = "obs_dim: 4\nact_dim: 1\nprecision: bf16\nbf16_fp32_first_layer: true\nbf16_fp32_critic_output: true\n";
  EXPECT_EQ(precision_name(checkpoint_learner_config(s)), "bf16_fp32_edges");
  s.learner_yaml = "obs_dim: 4\nact_dim: 1\nprecision: bf16\nbf16_fp32_first_layer: false\nbf16_fp32_critic_output: false\n";
  EXPECT_EQ(precision_name(checkpoint_learner_config(s)), "bf16");
  s.learner_yaml = "obs_dim: 4\nact_dim: 1\nprecision: fp32\nbf16_fp32_first_layer: true\nbf16_fp32_critic_output: true\n";
  EXPECT_EQ(precision_name(checkpoint_learner_config(s)), "fp32");
}

// The rows of an eval.csv without its wall-clock column.
std::vector<std::string> eval_rows(const std::string& path, size_t n) {
  std::ifstream in(path);
  std::vector<std::string> rows;
  // step, mean, std, min, max (the wall clock and the machine's load are the run's own).
  for (std::string line; rows.size() < n && std::getline(in, line);) {
    size_t at = 0;
    for (int k = 0; k < 5 && at != std::string::npos; ++k) at = line.find(',', at + 1);
    rows.push_back(line.substr(0, at));
  }
  return rows;
}

TEST(Remake, ACommittedRunRemadeFromItsConfigGivesItsFirstEvaluations) {
  // docs/trainer.md's command, on a shorter budget: 15,000 steps of a
  // committed SAC run, into a fresh folder (the run's own is not touched).
  const std::string run = std::string(OPAC_TEST_DATA_DIR) + "/../../results/runs/inverted_pendulum/sac/seed0";
  const std::vector<std::string> committed = eval_rows(run + "/eval.csv", 4);
  ASSERT_EQ(committed.size(), 4u);
  TempDir dir;
  Child child = Child::exec({OPAC_TRAIN_BINARY, "--config", run + "/config.yaml", "--steps", "15000", "--output",
                             dir.file("remake")});
  const std::optional<int> status = child.wait_exit(300);
  ASSERT_TRUE(status) << child.output();
  ASSERT_TRUE(WIFEXITED(*status) && WEXITSTATUS(*status) == 0) << child.output();
  EXPECT_EQ(eval_rows(dir.file("remake/eval.csv"), 4), committed);
  // The run's settings, as the committed config has them.
  std::ifstream yaml(dir.file("remake/config.yaml"));
  std::stringstream text;
  text << yaml.rdbuf();
  EXPECT_TRUE(contains(text.str(), "  preset: sac\n")) << text.str();
  EXPECT_TRUE(contains(text.str(), "  threads: 1\n")) << text.str();
  EXPECT_TRUE(contains(text.str(), "  precision: fp32\n")) << text.str();
  // A config that is not one is refused, saying why.
  std::ofstream(dir.file("bad.yaml")) << "trainer:\nnot a line\n";
  std::string output;
  Child bad = Child::exec({OPAC_TRAIN_BINARY, "--config", dir.file("bad.yaml"), "--print-config"});
  const std::optional<int> refused = bad.wait_exit(60);
  ASSERT_TRUE(refused);
  EXPECT_TRUE(WIFEXITED(*refused) && WEXITSTATUS(*refused) == 2) << bad.output();
  EXPECT_TRUE(contains(bad.output(), "--config")) << bad.output();
}

TEST(Divergence, ExitsThreeWithTheMessageKeepingTheLastGoodCheckpoint) {
  TempDir dir;
  std::string output;
  const int status = run_trainer({"--steps", "1000", "--eval-interval", "0", "--checkpoint-interval", "50", "--set",
                                  "critic_lr=1e30", "--output", dir.path()},
                                 &output);
  ASSERT_TRUE(WIFEXITED(status)) << describe_status(status);
  EXPECT_EQ(WEXITSTATUS(status), 3) << output;
  EXPECT_TRUE(contains(output, "training diverged at step 100: critic ")) << output;
  // The periodic checkpoint of step 100 would have followed its update.
  EXPECT_TRUE(contains(output, "the last good one is of step 50")) << output;
  EXPECT_EQ(state_in(dir.file("checkpoint.bin")).step, 50);
  EXPECT_FALSE(fs::exists(dir.file("DONE")));
}

}  // namespace
}  // namespace opac
