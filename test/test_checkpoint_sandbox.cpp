// The checkpoint folder of the agent's services (src/io/checkpoint_sandbox.cpp)
// and the message escaping it uses (src/util/printable.cpp).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core_test_support.hpp"
#include "opac/io/checkpoint_file.hpp"
#include "opac/io/checkpoint_sandbox.hpp"
#include "opac/util/printable.hpp"

namespace opac {
namespace {

namespace fs = std::filesystem;

class Sandbox : public ::testing::Test {
 protected:
  void SetUp() override {
    base_ = fs::canonical(dir_.path()).string();
    root_ = base_ + "/checkpoints";
    fs::create_directories(base_ + "/outside");
    write(base_ + "/outside/user_file.txt", "precious");
  }

  static void write(const std::string& path, const std::string& text) { std::ofstream(path) << text; }
  static std::string read(const std::string& path) {
    std::ifstream in(path);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  }
  // Expects `f` to throw std::invalid_argument mentioning `part`.
  template <typename F>
  static void expect_refused(F&& f, const std::string& part) {
    try {
      f();
      ADD_FAILURE() << "not refused (expected a message with '" << part << "')";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    }
  }

  opac_test::TempDir dir_;
  std::string base_, root_;
};

TEST_F(Sandbox, CreatesItsFolderAndResolvesRelativePathsInside) {
  CheckpointSandbox box(root_);
  EXPECT_TRUE(fs::is_directory(root_));
  EXPECT_EQ(box.folder(), root_);
  EXPECT_EQ(box.resolve_for_save("a.bin"), root_ + "/a.bin");
  EXPECT_EQ(box.resolve_for_save("runs/b.bin"), root_ + "/runs/b.bin");
  EXPECT_TRUE(fs::is_directory(root_ + "/runs")) << "the folder on the way of a save is created";
  EXPECT_EQ(box.resolve_for_load("./runs/../a.bin"), root_ + "/a.bin");
  EXPECT_EQ(box.resolve_for_load(root_ + "/a.bin"), root_ + "/a.bin") << "absolute paths inside are served";
}

TEST_F(Sandbox, PathsOutsideAndDotDotEscapesAreRefused) {
  CheckpointSandbox box(root_);
  const std::string user_file = base_ + "/outside/user_file.txt";
  expect_refused([&] { box.resolve_for_save(user_file); }, "outside the checkpoint folder");
  expect_refused([&] { box.resolve_for_load(user_file); }, "outside the checkpoint folder");
  expect_refused([&] { box.resolve_for_save("../outside/user_file.txt"); }, "outside");
  expect_refused([&] { box.resolve_for_save("sub/../../outside/x.bin"); }, "outside");
  expect_refused([&] { box.resolve_for_load("/etc/passwd"); }, "outside");
  // A sibling folder that shares the prefix is not inside.
  expect_refused([&] { box.resolve_for_save(base_ + "/checkpoints_evil/x.bin"); }, "outside");
  expect_refused([&] { box.resolve_for_save(""); }, "empty");
  expect_refused([&] { box.resolve_for_save(std::string("a\0b", 3)); }, "NUL");
  expect_refused([&] { box.resolve_for_save("."); }, "");
  expect_refused([&] { box.resolve_for_save(root_); }, "");
  EXPECT_EQ(read(user_file), "precious");
  EXPECT_FALSE(fs::exists(base_ + "/checkpoints_evil"));
}

TEST_F(Sandbox, SymlinksThatLeadOutAreRefusedAndThoseInsideFollowed) {
  CheckpointSandbox box(root_);
  fs::create_symlink(base_ + "/outside/user_file.txt", root_ + "/link_to_user_file");
  fs::create_directory_symlink(base_ + "/outside", root_ + "/link_to_outside");
  expect_refused([&] { box.resolve_for_save("link_to_user_file"); }, "outside");
  expect_refused([&] { box.resolve_for_load("link_to_user_file"); }, "outside");
  expect_refused([&] { box.resolve_for_save("link_to_outside/new.bin"); }, "outside");
  expect_refused([&] { box.resolve_for_load("link_to_outside/user_file.txt"); }, "outside");
  EXPECT_FALSE(fs::exists(base_ + "/outside/new.bin"));

  write_checkpoint_file(root_ + "/real.bin", {1, 2, 3});
  fs::create_symlink(root_ + "/real.bin", root_ + "/alias.bin");
  EXPECT_EQ(box.resolve_for_load("alias.bin"), root_ + "/real.bin");
}

TEST_F(Sandbox, OverwritingAFileThatIsNoCheckpointIsRefused) {
  CheckpointSandbox box(root_);
  write(root_ + "/notes.txt", "my notes");
  expect_refused([&] { box.resolve_for_save("notes.txt"); }, "not an opac checkpoint");
  EXPECT_EQ(read(root_ + "/notes.txt"), "my notes");
  fs::create_directory(root_ + "/folder");
  expect_refused([&] { box.resolve_for_save("folder"); }, "folder");
  // An existing checkpoint may be replaced.
  write_checkpoint_file(root_ + "/old.bin", {4, 5});
  EXPECT_EQ(box.resolve_for_save("old.bin"), root_ + "/old.bin");
}

TEST_F(Sandbox, RefusalsQuoteThePathEscaped) {
  CheckpointSandbox box(root_);
  try {
    box.resolve_for_save("/tmp/\xff\x1b[2J");
    ADD_FAILURE() << "not refused";
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("\\xff\\x1b[2J"), std::string::npos) << m;
    EXPECT_EQ(m.find('\x1b'), std::string::npos) << "a raw escape byte reached the message";
  }
}

TEST(Printable, EscapesEverythingButPrintableAscii) {
  EXPECT_EQ(printable("walker2d"), "walker2d");
  EXPECT_EQ(printable(std::string("a\\b\n\t\0\xff", 7)), "a\\\\b\\n\\t\\x00\\xff");
  EXPECT_EQ(printable(std::string(300, 'x'), 10), std::string(10, 'x') + "...");
}

}  // namespace
}  // namespace opac
