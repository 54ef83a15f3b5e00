// Checkpoints onto a full disk: a small tmpfs is mounted (as root, or with
// CAP_SYS_ADMIN; the test is skipped, saying why, where it cannot be) and
// filled. A save fails with an error naming the path and "No space left on
// device", the previous checkpoint stays whole, no temporary file is left,
// periodic checkpoints that fail do not end training, and the first interval
// after space is freed writes one again.
#include <gtest/gtest.h>

#include <sys/mount.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "opac/training/trainer.hpp"
#include "core_test_support.hpp"
#include "trainer_rig.hpp"

namespace opac {
namespace {

namespace fs = std::filesystem;
using opac_test::contains;
using opac_test::expect_throw_with;
using opac_test::temp_files;

class FullDisk : public ::testing::Test {
 protected:
  void SetUp() override {
    if (::mount("tmpfs", folder_.path().c_str(), "tmpfs", 0, "size=512k") != 0) {
      GTEST_SKIP() << "cannot mount a tmpfs on " << folder_.path() << ": " << std::strerror(errno)
                   << " (this test needs root or CAP_SYS_ADMIN)";
    }
    mounted_ = true;
  }
  void TearDown() override {
    if (mounted_) ::umount2(folder_.path().c_str(), MNT_DETACH);
  }

  // Fills the disk, then frees `keep_free` bytes of the filler.
  void fill_leaving(size_t keep_free) {
    const std::string filler = folder_.file("filler");
    {
      std::ofstream out(filler, std::ios::binary);
      const std::vector<char> block(4096, 'x');
      while (out.write(block.data(), block.size())) {
      }
    }
    fs::resize_file(filler, fs::file_size(filler) - keep_free);
  }

  opac_test::TempDir folder_;
  bool mounted_ = false;
};

TEST_F(FullDisk, SavesFailClearlyTheOldCheckpointStaysAndTrainingGoesOn) {
  TrainerConfig config = opac_test::small_config(17);
  config.total_steps = 1000;
  config.eval_interval = 0;
  config.checkpoint_interval = 100;
  config.checkpoint_replay_buffer = true;  // about 100 kB at step 300
  config.output_dir = folder_.path();
  opac_test::Rig rig(config, opac_test::small_learner());
  ASSERT_EQ(rig->train(300), 300);
  const std::string path = rig->default_checkpoint_path();
  ASSERT_EQ(rig->progress().last_checkpoint_step, 300);

  fill_leaving(16 * 1024);
  // A save: refused with the path and the cause.
  const std::string other = folder_.file("other.bin");
  expect_throw_with<std::runtime_error>([&] { rig->save_checkpoint(other, true); },
                                        {other, "No space left on device"});
  EXPECT_FALSE(fs::exists(other));
  EXPECT_TRUE(temp_files(folder_.path()).empty());

  // Periodic checkpoints at 400 and 500 fail; training goes on.
  std::vector<CheckpointReport> reports;
  rig->set_checkpoint_callback([&](const CheckpointReport& r) { reports.push_back(r); });
  ASSERT_EQ(rig->train(250), 250);
  ASSERT_EQ(reports.size(), 2u);
  for (const CheckpointReport& r : reports) {
    EXPECT_TRUE(contains(r.error, path)) << r.error;
    EXPECT_TRUE(contains(r.error, "No space left on device")) << r.error;
  }
  const TrainerProgress p = rig->progress();
  EXPECT_EQ(p.step, 550);
  EXPECT_FALSE(p.diverged);
  EXPECT_TRUE(contains(p.last_checkpoint_error, "No space left on device")) << p.last_checkpoint_error;
  EXPECT_EQ(p.last_checkpoint_step, 300);
  EXPECT_TRUE(temp_files(folder_.path()).empty());
  // The previous checkpoint is whole.
  TrainerConfig plain = config;
  plain.output_dir = "";
  opac_test::Rig reader(plain, opac_test::small_learner());
  const CheckpointChoice choice = reader->load_latest_checkpoint(path);
  EXPECT_EQ(choice.path, path);
  EXPECT_EQ(reader->step(), 300);

  // Space again: the next interval writes.
  fs::remove(folder_.file("filler"));
  ASSERT_EQ(rig->train(50), 50);
  ASSERT_EQ(reports.size(), 3u);
  EXPECT_EQ(reports[2].error, "");
  EXPECT_EQ(reports[2].step, 600);
  EXPECT_EQ(rig->progress().last_checkpoint_error, "");
  reader->load_latest_checkpoint(path);
  EXPECT_EQ(reader->step(), 600);
  reader->load_checkpoint(path + ".1");
  EXPECT_EQ(reader->step(), 300);
}

}  // namespace
}  // namespace opac
