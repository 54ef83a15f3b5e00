// A clean stop on SIGINT and SIGTERM for a long-running process (the
// headless trainer, the agent node): the first signal asks the program to
// stop (call Trainer::request_stop, then write a final checkpoint); a second
// one ends the process at once with exit status 128 + the signal.
//
// How: a handler on both signals writes the signal's number into a pipe, and
// a thread of this object reads it and calls the on_stop callback there, so
// the callback may do anything (log, lock, request a stop). The second signal
// is handled in the handler itself: a message to stderr, then _exit(), both
// async-signal-safe. A handler, rather than blocking the signals and waiting
// for them with sigwait(), because threads started before main() (OpenBLAS
// starts its pool when it is loaded) would not have them blocked, and a
// signal delivered to one of them would end the process.
//
// One object at a time per process. The ROS agent must tell roscpp not to
// install its own SIGINT handler (ros::init_options::NoSigintHandler).
#pragma once

#include <atomic>
#include <functional>
#include <mutex>
#include <string>
#include <thread>

namespace opac {

class StopSignals {
 public:
  // Installs the handlers; `program` prefixes the message of a second
  // signal ("<program>: second signal (SIGTERM), exiting at once"). Throws
  // std::logic_error if another StopSignals exists, std::runtime_error if
  // the handlers cannot be installed.
  explicit StopSignals(const std::string& program);
  // Stops the thread and puts the previous handlers back.
  ~StopSignals();
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

  // What the first signal does, called from this object's thread with the
  // signal's number. If the signal came already, it is called at once here.
  void on_stop(std::function<void(int signal)> callback);
  // The first signal received (SIGINT or SIGTERM), 0 if none yet.
  int received() const { return received_.load(); }

 private:
  void wait_for_signals();

  std::atomic<int> received_{0};
  std::mutex mutex_;  // callback_
  std::function<void(int)> callback_;
  std::thread waiter_;
};

// "SIGINT", "SIGTERM", or "signal N".
std::string signal_name(int signal);

}  // namespace opac
