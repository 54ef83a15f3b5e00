// The checkpoint files of src/io: the container (seal, unseal, read, write),
// the generations kept beside the newest (path.1, path.2, ...), the
// temporary files of dead writers, and the stages a write goes through.
//
//   Container     round trip, the CRC-32 check value, refusals
//   Generations   rotation for several keep values, keep lowered later,
//                 listing newest first, gaps
//   Temporaries   those of dead writers are removed at the next write,
//                 those of live ones stay; a failed write leaves none
//   WriteStages   the hook sees chunk, synced, rotated, renamed in order,
//                 and the target is complete at every stage
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <vector>

#include "opac/io/checkpoint_file.hpp"
#include "opac/io/checkpoint_generations.hpp"
#include "core_test_support.hpp"

namespace opac {
namespace {

namespace fs = std::filesystem;
using opac_test::expect_throw_with;
using opac_test::temp_files;
using opac_test::TempDir;

std::vector<uint8_t> payload_of(uint8_t tag, size_t size = 64) {
  std::vector<uint8_t> p(size);
  for (size_t i = 0; i < size; ++i) p[i] = static_cast<uint8_t>(tag + i);
  return p;
}

// The tag of the payload in a checkpoint file (its first byte).
int tag_of(const std::string& path) { return read_checkpoint_file(path).at(0); }

// A pid that belonged to a process that has exited and been reaped.
pid_t dead_pid() {
  const pid_t pid = ::fork();
  if (pid == 0) ::_exit(0);
  int status = 0;
  ::waitpid(pid, &status, 0);
  return pid;
}

TEST(Container, RoundTripAndTheCrcCheckValue) {
  TempDir dir;
  const std::vector<uint8_t> payload = {1, 2, 3, 250, 0, 7};
  write_checkpoint_file(dir.file("raw.bin"), payload);
  EXPECT_EQ(read_checkpoint_file(dir.file("raw.bin")), payload);
  EXPECT_EQ(unseal_checkpoint(seal_checkpoint(payload), "x"), payload);
  EXPECT_EQ(unseal_checkpoint(seal_checkpoint({}), "x"), std::vector<uint8_t>{});
  const std::string check = "123456789";
  EXPECT_EQ(crc32(reinterpret_cast<const uint8_t*>(check.data()), check.size()), 0xCBF43926u);
}

TEST(Container, UnsealRefusesForeignTruncatedCorruptAndOtherVersions) {
  const std::vector<uint8_t> good = seal_checkpoint(payload_of(9));
  auto refused = [](const std::vector<uint8_t>& bytes, const std::string& part) {
    try {
      unseal_checkpoint(bytes, "name.bin");
      ADD_FAILURE() << "accepted, expected '" << part << "'";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("name.bin"), std::string::npos) << e.what();
    }
  };
  refused({}, "not an opac checkpoint");
  refused(std::vector<uint8_t>(good.begin(), good.begin() + 10), "not an opac checkpoint");
  refused(std::vector<uint8_t>(good.begin(), good.end() - 1), "truncated");
  std::vector<uint8_t> longer = good;
  longer.push_back(0);
  refused(longer, "trailing");
  std::vector<uint8_t> flipped = good;
  flipped[30] ^= 0x04;
  refused(flipped, "checksum");
  std::vector<uint8_t> version = good;
  version[8] = 2;
  refused(version, "format version 2");
}

TEST(Container, WriteRefusesBadTargetsLeavingNothing) {
  TempDir dir;
  expect_throw_with<std::runtime_error>([&] { write_checkpoint_file("", payload_of(1)); }, {"empty"});
  const std::string missing = dir.file("no/such/folder/c.bin");
  expect_throw_with<std::runtime_error>([&] { write_checkpoint_file(missing, payload_of(1)); }, {missing, "No such file"});
  fs::create_directories(dir.file("folder/inside"));
  expect_throw_with<std::runtime_error>([&] { write_checkpoint_file(dir.file("folder"), payload_of(1)); },
                          {dir.file("folder"), "not a regular file"});
  EXPECT_TRUE(fs::is_directory(dir.file("folder/inside")));
  EXPECT_TRUE(temp_files(dir.path()).empty());
  EXPECT_THROW(write_checkpoint_file(dir.file("c.bin"), payload_of(1), 0), std::invalid_argument);
  EXPECT_FALSE(fs::exists(dir.file("c.bin")));
}

// After each write, path is the newest and path.k the k-th before it, up to
// keep - 1 of them.
TEST(Generations, RotationKeepsTheNewestKeepFiles) {
  for (int keep : {1, 2, 3, 5}) {
    SCOPED_TRACE("keep " + std::to_string(keep));
    TempDir dir;
    const std::string path = dir.file("checkpoint.bin");
    for (int written = 1; written <= 7; ++written) {
      write_checkpoint_file(path, payload_of(static_cast<uint8_t>(written)), keep);
      const std::vector<std::string> found = existing_generations(path);
      ASSERT_EQ(found.size(), static_cast<size_t>(std::min(written, keep)));
      for (size_t k = 0; k < found.size(); ++k) {
        EXPECT_EQ(found[k], generation_path(path, static_cast<int>(k)));
        EXPECT_EQ(tag_of(found[k]), written - static_cast<int>(k)) << found[k];
      }
      EXPECT_TRUE(temp_files(dir.path()).empty());
    }
  }
}

TEST(Generations, LoweringKeepRemovesTheSurplusAndGapsAreSkipped) {
  TempDir dir;
  const std::string path = dir.file("c.bin");
  for (int w = 1; w <= 5; ++w) write_checkpoint_file(path, payload_of(static_cast<uint8_t>(w)), 5);
  ASSERT_EQ(existing_generations(path).size(), 5u);
  write_checkpoint_file(path, payload_of(6), 2);
  const std::vector<std::string> found = existing_generations(path);
  ASSERT_EQ(found.size(), 2u);
  EXPECT_EQ(tag_of(path), 6);
  EXPECT_EQ(tag_of(generation_path(path, 1)), 5);

  // A gap (c.bin.1 lost): the listing goes on with the older ones, in order;
  // names that are not generations are ignored.
  for (int w = 7; w <= 9; ++w) write_checkpoint_file(path, payload_of(static_cast<uint8_t>(w)), 4);
  fs::remove(generation_path(path, 1));
  std::ofstream(dir.file("c.bin.01")) << "x";
  std::ofstream(dir.file("c.bin.x")) << "x";
  std::ofstream(dir.file("c.binary.1")) << "x";
  EXPECT_EQ(existing_generations(path),
            (std::vector<std::string>{path, generation_path(path, 2), generation_path(path, 3)}));
  write_checkpoint_file(path, payload_of(10), 4);
  EXPECT_EQ(tag_of(path), 10);
  EXPECT_EQ(tag_of(generation_path(path, 1)), 9);
  EXPECT_EQ(tag_of(generation_path(path, 3)), 7);  // was .2, and .3 (6) dropped out
  EXPECT_FALSE(fs::exists(generation_path(path, 2)));
  EXPECT_TRUE(existing_generations(dir.file("none.bin")).empty());
}

TEST(Temporaries, ThoseOfDeadWritersGoAtTheNextWriteThoseOfLiveOnesStay) {
  TempDir dir;
  const std::string path = dir.file("checkpoint.bin");
  write_checkpoint_file(path, payload_of(1));
  const std::string dead = path + ".tmp." + std::to_string(dead_pid()) + ".0";
  const std::string dead_link = path + ".tmp." + std::to_string(dead_pid()) + ".17";
  const std::string live_parent = path + ".tmp." + std::to_string(::getppid()) + ".3";
  const std::string mine = path + ".tmp." + std::to_string(::getpid()) + ".999999";
  const std::string other_file = dir.file("other.bin.tmp." + std::to_string(dead_pid()) + ".0");
  for (const auto& f : {dead, dead_link, live_parent, mine, other_file}) std::ofstream(f) << "half a checkpoint";
  write_checkpoint_file(path, payload_of(2), 3);
  EXPECT_FALSE(fs::exists(dead));
  EXPECT_FALSE(fs::exists(dead_link));
  EXPECT_TRUE(fs::exists(live_parent));
  EXPECT_TRUE(fs::exists(mine));
  EXPECT_TRUE(fs::exists(other_file));  // another checkpoint's
  EXPECT_EQ(tag_of(path), 2);
  EXPECT_EQ(tag_of(generation_path(path, 1)), 1);
}

TEST(WriteStages, HookSeesEveryStageAndTheTargetIsAlwaysComplete) {
  TempDir dir;
  const std::string path = dir.file("checkpoint.bin");
  write_checkpoint_file(path, payload_of(1, 1000), 3);
  std::vector<std::string> stages;
  std::vector<size_t> written;
  set_checkpoint_write_hook(
      [&](const char* stage, size_t done, size_t total) {
        stages.push_back(stage);
        written.push_back(done);
        EXPECT_LE(done, total);
        // At every stage the target is a whole checkpoint: the old one until
        // the rename, the new one after.
        EXPECT_EQ(tag_of(path), stages.back() == "renamed" ? 2 : 1) << stages.back();
      },
      300);
  write_checkpoint_file(path, payload_of(2, 1000), 3);
  set_checkpoint_write_hook(nullptr);
  const size_t total = seal_checkpoint(payload_of(2, 1000)).size();
  EXPECT_EQ(stages, (std::vector<std::string>{"chunk", "chunk", "chunk", "chunk", "synced", "rotated", "renamed"}));
  EXPECT_EQ(written, (std::vector<size_t>{300, 600, 900, total, total, total, total}));
  EXPECT_EQ(tag_of(generation_path(path, 1)), 1);
}

}  // namespace
}  // namespace opac
