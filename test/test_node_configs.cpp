// The nodes' private parameters, without a master: the checks the nodes
// share (config_params.hpp): which private names are unknown, and what can
// name a tf frame.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "core_test_support.hpp"
#include "opac/ros/config_params.hpp"

namespace opac {
namespace {

using opac_test::expect_throw_with;

// ---------------------------------------------------------------------------
// The shared checks
// ---------------------------------------------------------------------------
TEST(NodeParams, FramesAreNotEmptyAndDoNotStartWithASlash) {
  EXPECT_NO_THROW(check_frame_param("world_frame", "world"));
  EXPECT_NO_THROW(check_frame_param("frame_prefix", "", /*may_be_empty=*/true));
  EXPECT_NO_THROW(check_frame_param("frame_prefix", "eval/", /*may_be_empty=*/true));
  expect_throw_with<std::invalid_argument>([] { check_frame_param("world_frame", ""); },
                                           {"parameter ~world_frame is empty; it must name a frame"});
  expect_throw_with<std::invalid_argument>(
      [] { check_frame_param("frame_prefix", "/eval", true); },
      {"parameter ~frame_prefix is '/eval'; tf2 frames do not start with '/'"});
}

TEST(NodeParams, UnknownParamsAreThoseOfTheNamespaceOnly) {
  // A node's own namespace, not a longer one that starts alike.
  EXPECT_EQ(unknown_params({"/sim/a", "/sim2/b", "/sim/c/d", "/sim"}, "/sim", {"a"}),
            (std::vector<std::string>{"c"}));
  EXPECT_TRUE(unknown_params({}, "/sim", {}).empty());
}

}  // namespace
}  // namespace opac
