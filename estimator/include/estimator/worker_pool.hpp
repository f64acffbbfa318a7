// estimator/worker_pool.hpp: a fixed fork-join pool for the CPU backend.
//
// Threads are started in init() (the only allocation); run() hands out [begin, end) ranges of
// an index space and returns when all are done. Results never depend on how ranges are split:
// callers only give it work whose items are independent.
#pragma once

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
  uint64_t generation_ = 0;
  int32_t pending_ = 0;
  bool quit_ = false;
  RangeFn fn_ = nullptr;
  void* ctx_ = nullptr;
  int32_t n_ = 0;
};

}  // namespace poleslam::estimator
