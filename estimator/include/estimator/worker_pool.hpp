// estimator/worker_pool.hpp: a fixed fork-join pool for the CPU backend.
//
// Threads are started in init() (the only allocation); run() hands out [begin, end) ranges of
// an index space and returns when all are done. Results never depend on how ranges are split:
// callers only give it work whose items are independent.
//
// Hand-offs: a filter step runs several short phases back to back, and waking a thread through
// a condition variable costs tens of microseconds on a VM, as much as a phase of 1,024
// particles. So a worker that has finished spins for a bounded time (kSpinRounds pause
// instructions, about 20-50 us) on the job counter before it sleeps, and run() spins likewise
// for the workers to finish. Sleeping and waking go through the mutex and condition variables
// as before, so a worker that has gone to sleep is never missed.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <thread>

namespace poleslam::estimator {

class WorkerPool {
 public:
  using RangeFn = void (*)(void* ctx, int32_t begin, int32_t end);

  WorkerPool() = default;
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  /// Starts threads - 1 workers (the caller is the last). @return false if a thread failed.
  bool init(int32_t threads);
  int32_t threads() const { return threads_; }

  /// Runs fn over [0, n) split into threads() contiguous ranges; blocks until all finished.
  void run(int32_t n, RangeFn fn, void* ctx);

  /// Convenience: f(begin, end) for any callable, without std::function (no allocation).
  template <typename F>
  void for_ranges(int32_t n, F& f) {
    run(
        n, [](void* c, int32_t b, int32_t e) { (*static_cast<F*>(c))(b, e); }, &f);
  }

 private:
  void worker_main(int32_t index);
  void stop();

  int32_t threads_ = 1;
  std::unique_ptr<std::thread[]> workers_;
  std::mutex mutex_;
  std::condition_variable start_cv_;
  std::condition_variable done_cv_;
  // generation_ is bumped (release, under mutex_) after fn_, ctx_ and n_ are written; a worker
  // reads those after seeing the new generation (acquire). They are rewritten only after
  // pending_ has reached 0, i.e. after every worker has read them.
  std::atomic<uint64_t> generation_{0};
  std::atomic<int32_t> pending_{0};
  std::atomic<bool> quit_{false};
  RangeFn fn_ = nullptr;
  void* ctx_ = nullptr;
  int32_t n_ = 0;
};

}  // namespace poleslam::estimator
