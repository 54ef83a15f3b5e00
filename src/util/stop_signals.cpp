#include "opac/util/stop_signals.hpp"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace opac {
namespace {

// The process-wide state the handler reaches (async-signal-safe only).
std::atomic<bool> installed{false};
std::atomic<int> signals_seen{0};
int pipe_fds[2] = {-1, -1};
char second_message[2][160];  // [0]: SIGINT, [1]: SIGTERM
size_t second_length[2] = {0, 0};
struct sigaction previous[2];
constexpr int kSignals[2] = {SIGINT, SIGTERM};

void handle(int signal) {
  const int saved_errno = errno;
  const int k = signal == SIGINT ? 0 : 1;
  if (signals_seen.fetch_add(1) > 0) {
    ssize_t ignored = ::write(STDERR_FILENO, second_message[k], second_length[k]);
    (void)ignored;
    ::_exit(128 + signal);
  }
  const unsigned char byte = static_cast<unsigned char>(signal);
  ssize_t ignored = ::write(pipe_fds[1], &byte, 1);
  (void)ignored;
  errno = saved_errno;
}

// Puts back the previous handlers of the first `handlers` signals and
// closes the pipe.
void uninstall(int handlers) {
  for (int k = 0; k < handlers; ++k) ::sigaction(kSignals[k], &previous[k], nullptr);
  ::close(pipe_fds[0]);
  ::close(pipe_fds[1]);
  pipe_fds[0] = pipe_fds[1] = -1;
  installed.store(false);
}

}  // namespace

std::string signal_name(int signal) {
  if (signal == SIGINT) return "SIGINT";
  if (signal == SIGTERM) return "SIGTERM";
  return "signal " + std::to_string(signal);
}

StopSignals::StopSignals(const std::string& program) {
  if (installed.exchange(true)) throw std::logic_error("StopSignals: only one may exist at a time");
  if (::pipe2(pipe_fds, O_CLOEXEC) != 0) {
    installed.store(false);
    throw std::runtime_error(std::string("StopSignals: cannot create a pipe: ") + std::strerror(errno));
  }
  signals_seen.store(0);
  for (int k = 0; k < 2; ++k) {
    const std::string text = program + ": second signal (" + signal_name(kSignals[k]) +
                             "), exiting at once without a final checkpoint\n";
    second_length[k] = std::min(text.size(), sizeof(second_message[k]));
    std::memcpy(second_message[k], text.data(), second_length[k]);
  }
  struct sigaction action;
  std::memset(&action, 0, sizeof(action));
  action.sa_handler = handle;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;
  for (int k = 0; k < 2; ++k) {
    if (::sigaction(kSignals[k], &action, &previous[k]) != 0) {
      const std::string message = std::string("StopSignals: cannot install a handler: ") + std::strerror(errno);
      uninstall(k);
      throw std::runtime_error(message);
    }
  }
  // A signal before the thread runs waits in the pipe.
  try {
    waiter_ = std::thread([this] { wait_for_signals(); });
  } catch (...) {
    uninstall(2);
    throw;
  }
}

StopSignals::~StopSignals() {
  const unsigned char stop = 0;  // not a signal number: the thread ends
  ssize_t ignored = ::write(pipe_fds[1], &stop, 1);
  (void)ignored;
  waiter_.join();
  uninstall(2);
}

void StopSignals::on_stop(std::function<void(int signal)> callback) {
  std::lock_guard<std::mutex> lock(mutex_);
  callback_ = std::move(callback);
  if (callback_ && received_.load() != 0) callback_(received_.load());
}

void StopSignals::wait_for_signals() {
  for (;;) {
    unsigned char byte = 0;
    const ssize_t n = ::read(pipe_fds[0], &byte, 1);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0 || byte == 0) return;
    received_.store(byte);
    std::lock_guard<std::mutex> lock(mutex_);
    if (callback_) callback_(byte);
  }
}

}  // namespace opac
