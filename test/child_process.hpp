#pragma once
// A child process for the core gtests that stop, signal and kill trainers:
// a fork running a function, or an executable, with its stderr read by the
// test line by line (with timeouts, no sleeps) and its stdin written by it.

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace opac_test {

class Child {
 public:
  // Forks; the child runs `body` (its stderr and stdin are the pipes) and
  // _exit()s with what it returns.
  static Child fork_running(const std::function<int()>& body) {
    Child c;
    c.start([&] { ::_exit(body()); });
    return c;
  }
  // Runs `argv` (argv[0] a path) with stdout to /dev/null.
  static Child exec(const std::vector<std::string>& argv) {
    Child c;
    c.start([&] {
      const int null = ::open("/dev/null", O_WRONLY);
      ::dup2(null, STDOUT_FILENO);
      std::vector<char*> args;
      for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      ::execv(args[0], args.data());
      std::perror("execv");
      ::_exit(127);
    });
    return c;
  }

  Child(Child&& other) noexcept { *this = std::move(other); }
  Child& operator=(Child&& other) noexcept {
    pid_ = other.pid_;
    err_ = other.err_;
    in_ = other.in_;
    buffer_ = std::move(other.buffer_);
    output_ = std::move(other.output_);
    other.pid_ = -1;
    other.err_ = other.in_ = -1;
    return *this;
  }
  ~Child() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      int status;
      ::waitpid(pid_, &status, 0);
    }
    if (err_ >= 0) ::close(err_);
    if (in_ >= 0) ::close(in_);
  }

  pid_t pid() const { return pid_; }
  void signal(int sig) const { ::kill(pid_, sig); }
  // Writes `text` to the child's stdin.
  void send(const std::string& text) const {
    if (::write(in_, text.data(), text.size()) != static_cast<ssize_t>(text.size())) {
      throw std::runtime_error("cannot write to the child");
    }
  }

  // The next whole line of the child's stderr that satisfies `wanted`
  // (earlier lines are skipped), or nullopt at end of output or after
  // timeout_s seconds.
  std::optional<std::string> wait_for_line(const std::function<bool(const std::string&)>& wanted, double timeout_s) {
    const auto deadline = deadline_after(timeout_s);
    for (;;) {
      const auto newline = buffer_.find('\n');
      if (newline != std::string::npos) {
        std::string line = buffer_.substr(0, newline);
        buffer_.erase(0, newline + 1);
        if (wanted(line)) return line;
        continue;
      }
      if (!read_some(deadline)) return std::nullopt;
    }
  }
  // The next line, whatever it is.
  std::optional<std::string> next_line(double timeout_s) {
    return wait_for_line([](const std::string&) { return true; }, timeout_s);
  }

  // Reads the rest of the output and reaps the child: its wait status, or
  // nullopt if it had not ended after timeout_s seconds (it is then killed).
  std::optional<int> wait_exit(double timeout_s) {
    const auto deadline = deadline_after(timeout_s);
    while (read_some(deadline)) {
    }
    if (std::chrono::steady_clock::now() >= deadline) return std::nullopt;
    int status = 0;
    ::waitpid(pid_, &status, 0);
    pid_ = -1;
    return status;
  }
  // Kills the child with SIGKILL and reaps it.
  void kill_now() {
    ::kill(pid_, SIGKILL);
    int status;
    ::waitpid(pid_, &status, 0);
    pid_ = -1;
  }

  // Everything the child wrote to stderr so far.
  const std::string& output() const { return output_; }

 private:
  Child() = default;

  void start(const std::function<void()>& in_child) {
    int err[2], in[2];
    if (::pipe(err) != 0 || ::pipe(in) != 0) throw std::runtime_error("pipe failed");
    std::fflush(nullptr);
    pid_ = ::fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      ::dup2(err[1], STDERR_FILENO);
      ::dup2(in[0], STDIN_FILENO);
      ::close(err[0]);
      ::close(err[1]);
      ::close(in[0]);
      ::close(in[1]);
      in_child();
      ::_exit(0);
    }
    ::close(err[1]);
    ::close(in[0]);
    err_ = err[0];
    in_ = in[1];
    ::fcntl(in_, F_SETFD, FD_CLOEXEC);
    ::fcntl(err_, F_SETFD, FD_CLOEXEC);
  }

  static std::chrono::steady_clock::time_point deadline_after(double seconds) {
    return std::chrono::steady_clock::now() +
           std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(seconds));
  }

  // Appends what the child wrote; false at end of output or at the deadline.
  bool read_some(std::chrono::steady_clock::time_point deadline) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) return false;
    pollfd p{err_, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) return false;
    char chunk[4096];
    const ssize_t n = ::read(err_, chunk, sizeof(chunk));
    if (n <= 0) return false;
    buffer_.append(chunk, static_cast<size_t>(n));
    output_.append(chunk, static_cast<size_t>(n));
    return true;
  }

  pid_t pid_ = -1;
  int err_ = -1;
  int in_ = -1;
  std::string buffer_;
  std::string output_;
};

// "signalled by N" or "exited with N", for messages.
inline std::string describe_status(int status) {
  if (WIFSIGNALED(status)) return "killed by signal " + std::to_string(WTERMSIG(status));
  return "exited with " + std::to_string(WEXITSTATUS(status));
}

}  // namespace opac_test
