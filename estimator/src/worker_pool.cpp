#include "estimator/worker_pool.hpp"

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

namespace poleslam::estimator {
namespace {

// Pause instructions a thread spins before it sleeps (see worker_pool.hpp).
constexpr int32_t kSpinRounds = 4096;

inline void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
  _mm_pause();
#elif defined(__aarch64__)
  __asm__ __volatile__("yield");
#endif
}

}  // namespace

WorkerPool::~WorkerPool() {
  stop();
}

void WorkerPool::stop() {
  if (!workers_) return;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    quit_.store(true, std::memory_order_release);
  }
  start_cv_.notify_all();
  for (int32_t i = 0; i < threads_ - 1; ++i) {
    if (workers_[i].joinable()) workers_[i].join();
  }
  workers_.reset();
  quit_.store(false, std::memory_order_relaxed);
  // New workers start from generation 0 (worker_main's `seen`): without this reset a second
  // init() would start them on the previous job's stale function and context.
  generation_.store(0, std::memory_order_relaxed);
}

bool WorkerPool::init(int32_t threads) {
  stop();
  threads_ = threads < 1 ? 1 : threads;
  if (threads_ == 1) return true;
  workers_.reset(new (std::nothrow) std::thread[threads_ - 1]);
  if (!workers_) {
    threads_ = 1;
    return false;
  }
  for (int32_t i = 0; i < threads_ - 1; ++i) {
    try {
      workers_[i] = std::thread(&WorkerPool::worker_main, this, i + 1);
    } catch (...) {
      // Thread creation failed (resource limits): run with the threads we have.
      threads_ = i + 1;
      return false;
    }
  }
  return true;
}

void WorkerPool::worker_main(int32_t index) {
  uint64_t seen = 0;
  for (;;) {
    uint64_t g = generation_.load(std::memory_order_acquire);
    for (int32_t i = 0; i < kSpinRounds && g == seen; ++i) {
      if (quit_.load(std::memory_order_acquire)) return;
      cpu_relax();
      g = generation_.load(std::memory_order_acquire);
    }
    if (g == seen) {
      std::unique_lock<std::mutex> lock(mutex_);
      start_cv_.wait(lock, [&] {
        return quit_.load(std::memory_order_acquire) ||
               generation_.load(std::memory_order_acquire) != seen;
      });
      g = generation_.load(std::memory_order_acquire);
    }
    if (quit_.load(std::memory_order_acquire)) return;
    seen = g;
    const RangeFn fn = fn_;
    void* const ctx = ctx_;
    const int32_t n = n_;
    const int64_t begin = static_cast<int64_t>(n) * index / threads_;
    const int64_t end = static_cast<int64_t>(n) * (index + 1) / threads_;
    if (end > begin) fn(ctx, static_cast<int32_t>(begin), static_cast<int32_t>(end));
    if (pending_.fetch_sub(1, std::memory_order_acq_rel) == 1) {
      // The caller may be asleep: wake it under the mutex it checks the count under.
      std::lock_guard<std::mutex> lock(mutex_);
      done_cv_.notify_one();
    }
  }
}

void WorkerPool::run(int32_t n, RangeFn fn, void* ctx) {
  if (threads_ == 1 || n < 2) {
    if (n > 0) fn(ctx, 0, n);
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    fn_ = fn;
    ctx_ = ctx;
    n_ = n;
    pending_.store(threads_ - 1, std::memory_order_relaxed);
    generation_.fetch_add(1, std::memory_order_release);
  }
  start_cv_.notify_all();
  const int32_t end0 = static_cast<int32_t>(static_cast<int64_t>(n) / threads_);
  if (end0 > 0) fn(ctx, 0, end0);
  for (int32_t i = 0; i < kSpinRounds && pending_.load(std::memory_order_acquire) != 0; ++i) {
    cpu_relax();
  }
  if (pending_.load(std::memory_order_acquire) != 0) {
    std::unique_lock<std::mutex> lock(mutex_);
    done_cv_.wait(lock, [&] { return pending_.load(std::memory_order_acquire) == 0; });
  }
}

}  // namespace poleslam::estimator
