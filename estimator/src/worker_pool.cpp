#include "estimator/worker_pool.hpp"

namespace poleslam::estimator {

WorkerPool::~WorkerPool() {
  stop();
}

void WorkerPool::stop() {
  if (!workers_) return;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    quit_ = true;
  }
  start_cv_.notify_all();
  for (int32_t i = 0; i < threads_ - 1; ++i) {
    if (workers_[i].joinable()) workers_[i].join();
  }
  workers_.reset();
  quit_ = false;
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
    RangeFn fn;
    void* ctx;
    int32_t n;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      start_cv_.wait(lock, [&] { return quit_ || generation_ != seen; });
      if (quit_) return;
      seen = generation_;
      fn = fn_;
      ctx = ctx_;
      n = n_;
    }
    const int64_t begin = static_cast<int64_t>(n) * index / threads_;
    const int64_t end = static_cast<int64_t>(n) * (index + 1) / threads_;
    if (end > begin) fn(ctx, static_cast<int32_t>(begin), static_cast<int32_t>(end));
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (--pending_ == 0) done_cv_.notify_one();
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
    pending_ = threads_ - 1;
    ++generation_;
  }
  start_cv_.notify_all();
  const int32_t end0 = static_cast<int32_t>(static_cast<int64_t>(n) / threads_);
  if (end0 > 0) fn(ctx, 0, end0);
  std::unique_lock<std::mutex> lock(mutex_);
  done_cv_.wait(lock, [&] { return pending_ == 0; });
}

}  // namespace poleslam::estimator
