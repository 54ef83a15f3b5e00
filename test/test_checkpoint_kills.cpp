// kill -9 at 24 points of a training run with periodic checkpoints (with the
// replay buffer, three generations kept): a forked child trains, reporting
// every step and every stage of every checkpoint write (the write goes in
// chunks), and waits for the test before going on; the test kills it with
// SIGKILL at the chosen report, so the point of the kill is exact. After
// every kill the newest complete checkpoint (the last one whose rename the
// child reported) is checkpoint.bin and loads, the next child resumes from
// it, and its first save leaves no temporary file behind (those of the
// killed writers are cleared).
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "opac/io/checkpoint_file.hpp"
#include "opac/training/trainer.hpp"
#include "child_process.hpp"
#include "core_test_support.hpp"
#include "trainer_rig.hpp"

namespace opac {
namespace {

using opac_test::Child;
using opac_test::TempDir;
using opac_test::temp_files;

constexpr int kCheckpointInterval = 25;
constexpr size_t kChunkBytes = 4096;

TrainerConfig run_config(const std::string& dir) {
  TrainerConfig c = opac_test::small_config(31);
  c.total_steps = 1000000;
  c.random_steps = 40;
  c.eval_interval = 0;
  c.checkpoint_interval = kCheckpointInterval;
  c.checkpoint_replay_buffer = true;
  c.checkpoint_keep = 3;
  c.replay_capacity = 300;
  c.output_dir = dir;
  c.progress_interval_s = 1e-9;  // a progress report after every step
  return c;
}

void report(const std::string& line) {
  const std::string text = line + "\n";
  ssize_t ignored = ::write(STDERR_FILENO, text.data(), text.size());
  (void)ignored;
}

// Waits for the test's go-ahead ('g'); ends the child if the test is gone.
void wait_for_go() {
  char byte = 0;
  if (::read(STDIN_FILENO, &byte, 1) != 1) ::_exit(1);
}

// The child: resume from the newest checkpoint (if any), then train,
// reporting and waiting at every step and every stage of every write.
int train_reporting(const std::string& dir) {
  opac_test::Rig rig(run_config(dir), opac_test::small_learner());
  Trainer& t = *rig;
  const std::string path = t.default_checkpoint_path();
  if (std::filesystem::exists(path)) {
    const CheckpointChoice choice = t.load_latest_checkpoint(path);
    report("resumed " + std::to_string(t.step()) + " refused " + std::to_string(choice.refused.size()));
  } else {
    report("fresh");
  }
  set_checkpoint_write_hook(
      [&t](const char* stage, size_t written, size_t total) {
        report("write " + std::string(stage) + " " + std::to_string(written) + " " + std::to_string(total) + " " +
               std::to_string(t.step()));
        wait_for_go();
      },
      kChunkBytes);
  t.set_progress_callback([](const TrainerProgress& p) {
    if (!p.training) return;
    report("step " + std::to_string(p.step));
    wait_for_go();
  });
  t.train(0);
  return 0;
}

struct Event {
  std::string kind;  // "step" or a write stage
  int64_t step = 0;
  size_t written = 0, total = 0;
};

Event parse(const std::string& line) {
  std::istringstream in(line);
  Event e;
  std::string word;
  in >> word;
  if (word == "step") {
    e.kind = "step";
    in >> e.step;
  } else {
    in >> e.kind >> e.written >> e.total >> e.step;
  }
  return e;
}

// Where a life is killed: at the `write`-th checkpoint write of the life
// (1 = its first), at the first report that `at` accepts.
struct KillPoint {
  std::string name;
  int write;
  bool (*at)(const Event&);
};

const std::vector<KillPoint>& kill_points() {
  static const std::vector<KillPoint> points = {
      {"between checkpoints", 1, [](const Event& e) { return e.kind == "step" && e.step % kCheckpointInterval == 7; }},
      {"after the first chunk", 1, [](const Event& e) { return e.kind == "chunk" && e.written == kChunkBytes; }},
      {"half written", 1, [](const Event& e) { return e.kind == "chunk" && 2 * e.written >= e.total; }},
      {"every byte written, before fsync", 2, [](const Event& e) { return e.kind == "chunk" && e.written == e.total; }},
      {"synced, before rotation", 1, [](const Event& e) { return e.kind == "synced"; }},
      {"rotated, before the rename", 2, [](const Event& e) { return e.kind == "rotated"; }},
      {"renamed", 1, [](const Event& e) { return e.kind == "renamed"; }},
      {"the step after resuming", 0, [](const Event& e) { return e.kind == "step"; }},
  };
  return points;
}

TEST(KillNine, EveryKillLeavesTheNewestCompleteCheckpointAndTrainingResumesFromIt) {
  TempDir dir;
  const std::string path = dir.file("checkpoint.bin");
  opac_test::Rig verifier(run_config(""), opac_test::small_learner());
  int64_t committed = -1;  // step of the newest checkpoint whose rename was reported
  int kills = 0, clean_first_saves = 0;
  constexpr int kLives = 24;
  for (int life = 0; life < kLives; ++life) {
    const KillPoint& point = kill_points()[life % kill_points().size()];
    SCOPED_TRACE("life " + std::to_string(life) + ", kill " + point.name);
    Child child = Child::fork_running([&] { return train_reporting(dir.path()); });
    const auto first = child.next_line(60);
    ASSERT_TRUE(first) << child.output();
    if (committed < 0) {
      EXPECT_EQ(*first, "fresh");
    } else {
      EXPECT_EQ(*first, "resumed " + std::to_string(committed) + " refused 0");
    }
    int writes = 0;
    bool first_save_checked = false;
    Event last;
    for (;;) {
      const auto line = child.next_line(60);
      ASSERT_TRUE(line) << "the child ended: " << child.output();
      const Event e = parse(*line);
      if (e.kind == "chunk" && e.written <= kChunkBytes) ++writes;
      if (e.kind == "renamed" && !first_save_checked) {
        // The first save of a life leaves no temporary file behind, those of
        // killed writers included.
        EXPECT_TRUE(temp_files(dir.path()).empty()) << temp_files(dir.path()).front();
        first_save_checked = true;
        ++clean_first_saves;
      }
      if (e.kind == "renamed") committed = e.step;
      if (writes >= point.write && point.at(e)) {
        last = e;
        break;
      }
      child.send("g");
    }
    child.kill_now();
    ++kills;
    // Killed in a write before its rename: its temporary file is left.
    const bool mid_write = last.kind == "chunk" || last.kind == "synced" || last.kind == "rotated";
    EXPECT_EQ(temp_files(dir.path()).empty(), !mid_write);
    // The newest complete checkpoint is checkpoint.bin and it loads.
    ASSERT_GE(committed, 0) << "no checkpoint was committed before the kill";
    const CheckpointChoice choice = verifier->load_latest_checkpoint(path);
    EXPECT_EQ(choice.path, path);
    EXPECT_TRUE(choice.refused.empty());
    EXPECT_EQ(verifier->step(), committed);
  }
  // A last life after the last kill: resumes and saves cleanly.
  Child child = Child::fork_running([&] { return train_reporting(dir.path()); });
  ASSERT_EQ(child.next_line(60).value_or(""), "resumed " + std::to_string(committed) + " refused 0");
  for (;;) {
    const auto line = child.next_line(60);
    ASSERT_TRUE(line) << child.output();
    if (parse(*line).kind == "renamed") break;
    child.send("g");
  }
  EXPECT_TRUE(temp_files(dir.path()).empty());
  child.kill_now();
  EXPECT_EQ(kills, kLives);
  EXPECT_GE(clean_first_saves, kLives / 2);
  RecordProperty("kills", kills);
  std::printf("kill -9 survived: %d kills at %zu kinds of points, last checkpoint at step %lld\n", kills,
              kill_points().size(), static_cast<long long>(committed));
}

}  // namespace
}  // namespace opac
