// StopSignals (src/util/stop_signals.cpp), in child processes: the first
// SIGINT or SIGTERM calls the on_stop callback, a second one ends the process
// at once with 128 + the signal, a thread that existed before does not take
// the process down, and the previous handlers come back afterwards.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <string>
#include <thread>

#include "opac/util/stop_signals.hpp"
#include "child_process.hpp"

namespace opac {
namespace {

using opac_test::Child;
using opac_test::describe_status;

bool starts_with(const std::string& line, const std::string& prefix) { return line.compare(0, prefix.size(), prefix) == 0; }

// Writes one line to stderr (the test's pipe) at once.
void report(const std::string& line) {
  const std::string text = line + "\n";
  ssize_t ignored = ::write(STDERR_FILENO, text.data(), text.size());
  (void)ignored;
}

// Blocks until the test writes a byte to stdin (or closes it).
void wait_for_parent() {
  char byte;
  ssize_t ignored = ::read(STDIN_FILENO, &byte, 1);
  (void)ignored;
}

TEST(StopSignals, TheFirstSignalCallsOnStopASecondExitsAtOnce) {
  for (const int first : {SIGINT, SIGTERM}) {
    const int second = first == SIGINT ? SIGTERM : SIGINT;
    SCOPED_TRACE(signal_name(first) + " then " + signal_name(second));
    Child child = Child::fork_running([] {
      // A thread from before, with the signals not blocked (as OpenBLAS's
      // pool): a signal it takes must not end the process.
      std::thread early(wait_for_parent);
      early.detach();
      StopSignals signals("child");
      signals.on_stop([](int signal) { report("stop " + signal_name(signal)); });
      report("ready");
      for (;;) wait_for_parent();  // a final checkpoint that takes long
      return 0;
    });
    ASSERT_TRUE(child.wait_for_line([](const std::string& l) { return l == "ready"; }, 20));
    child.signal(first);
    const auto stop = child.wait_for_line([](const std::string& l) { return starts_with(l, "stop "); }, 20);
    ASSERT_TRUE(stop) << child.output();
    EXPECT_EQ(*stop, "stop " + signal_name(first));
    child.signal(second);
    const auto status = child.wait_exit(20);
    ASSERT_TRUE(status) << child.output();
    ASSERT_TRUE(WIFEXITED(*status)) << describe_status(*status);
    EXPECT_EQ(WEXITSTATUS(*status), 128 + second);
    EXPECT_NE(child.output().find("child: second signal (" + signal_name(second) + "), exiting at once"),
              std::string::npos)
        << child.output();
  }
}

TEST(StopSignals, ASignalBeforeTheCallbackIsHandedToIt) {
  Child child = Child::fork_running([] {
    StopSignals signals("child");
    ::raise(SIGTERM);
    signals.on_stop([](int signal) { report("stop " + signal_name(signal)); });
    wait_for_parent();
    return signals.received() == SIGTERM ? 0 : 1;
  });
  const auto stop = child.wait_for_line([](const std::string& l) { return starts_with(l, "stop "); }, 20);
  ASSERT_TRUE(stop) << child.output();
  EXPECT_EQ(*stop, "stop SIGTERM");
  child.send("x");
  const auto status = child.wait_exit(20);
  ASSERT_TRUE(status);
  ASSERT_TRUE(WIFEXITED(*status)) << describe_status(*status);
  EXPECT_EQ(WEXITSTATUS(*status), 0);
  EXPECT_EQ(child.output().find("stop SIGTERM\nstop"), std::string::npos) << "called twice: " << child.output();
}

TEST(StopSignals, OneAtATimeAndThePreviousHandlersComeBack) {
  struct sigaction before_int, before_term, after_int, after_term;
  ::sigaction(SIGINT, nullptr, &before_int);
  ::sigaction(SIGTERM, nullptr, &before_term);
  {
    StopSignals signals("test");
    EXPECT_EQ(signals.received(), 0);
    EXPECT_THROW(StopSignals second("test"), std::logic_error);
    struct sigaction now;
    ::sigaction(SIGINT, nullptr, &now);
    EXPECT_NE(now.sa_handler, before_int.sa_handler);
  }
  ::sigaction(SIGINT, nullptr, &after_int);
  ::sigaction(SIGTERM, nullptr, &after_term);
  EXPECT_EQ(after_int.sa_handler, before_int.sa_handler);
  EXPECT_EQ(after_term.sa_handler, before_term.sa_handler);
  StopSignals again("test");  // and a new one may be made
  EXPECT_EQ(signal_name(SIGHUP), "signal " + std::to_string(SIGHUP));
}

}  // namespace
}  // namespace opac
