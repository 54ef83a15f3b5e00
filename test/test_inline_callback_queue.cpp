// InlineCallbackQueue: a callback added is run at once, in the adding
// thread, retried while it answers TryAgain, and nothing is left pending.
#include <gtest/gtest.h>

#include <boost/make_shared.hpp>

#include <thread>

#include "opac/ros/inline_callback_queue.hpp"

namespace {

// Answers TryAgain `busy` times, then Success; records the calling threads.
class CountingCallback : public ros::CallbackInterface {
 public:
  explicit CountingCallback(int busy) : busy_(busy) {}
  CallResult call() override {
    ++calls;
    caller = std::this_thread::get_id();
    return calls <= busy_ ? TryAgain : Success;
  }
  int calls = 0;
  std::thread::id caller;

 private:
  int busy_;
};

TEST(InlineCallbackQueue, RunsTheCallbackInTheAddingThreadBeforeReturning) {
  auto cb = boost::make_shared<CountingCallback>(0);
  opac::InlineCallbackQueue::instance().addCallback(cb, 1);
  EXPECT_EQ(cb->calls, 1);
  EXPECT_EQ(cb->caller, std::this_thread::get_id());

  std::thread other([&] { opac::InlineCallbackQueue::instance().addCallback(cb, 1); });
  const std::thread::id other_id = other.get_id();
  other.join();
  EXPECT_EQ(cb->calls, 2);
  EXPECT_EQ(cb->caller, other_id);
}

TEST(InlineCallbackQueue, RetriesACallbackThatAsksToBeCalledAgain) {
  auto cb = boost::make_shared<CountingCallback>(3);
  opac::InlineCallbackQueue::instance().addCallback(cb, 7);
  EXPECT_EQ(cb->calls, 4);  // three TryAgain, then Success
}

TEST(InlineCallbackQueue, RemovingAnOwnerCallsNothing) {
  auto cb = boost::make_shared<CountingCallback>(0);
  opac::InlineCallbackQueue::instance().removeByID(1);
  EXPECT_EQ(cb->calls, 0);
  opac::InlineCallbackQueue::instance().addCallback(cb, 1);
  opac::InlineCallbackQueue::instance().removeByID(1);
  EXPECT_EQ(cb->calls, 1);
}

}  // namespace
