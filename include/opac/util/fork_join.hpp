// A fixed team of threads that runs one task on every member at once:
// run(f) calls f(0) on the calling thread and f(1) ... f(n-1) on persistent
// workers, and returns when all are done. Workers spin briefly, then sleep,
// between tasks, so a team costs little while the caller does other work.
// run() does not allocate; an exception thrown by any member is rethrown by
// run() in the caller.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace opac {

class ForkJoin {
 public:
  explicit ForkJoin(int threads);
  ~ForkJoin();
  ForkJoin(const ForkJoin&) = delete;
  ForkJoin& operator=(const ForkJoin&) = delete;

  int size() const { return static_cast<int>(workers_.size()) + 1; }

  // Calls f(i) for i in [0, size()) concurrently; f must be callable as f(int).
  template <typename F>
  void run(F& f) {
    run_task(&invoke<F>, &f);
  }

 private:
  using Task = void (*)(void*, int);
  template <typename F>
  static void invoke(void* context, int member) {
    (*static_cast<F*>(context))(member);
  }
  void run_task(Task task, void* context);
  void work(int member);

  std::vector<std::thread> workers_;
  std::vector<std::exception_ptr> errors_;
  Task task_ = nullptr;
  void* context_ = nullptr;
  std::atomic<uint64_t> generation_{0};
  std::atomic<int> pending_{0};
  std::atomic<int> sleeping_{0};
  std::atomic<bool> stop_{false};
  std::mutex mutex_;
  std::condition_variable wake_;
};

}  // namespace opac
