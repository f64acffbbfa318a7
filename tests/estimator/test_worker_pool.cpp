// WorkerPool: every index exactly once per run, for many short runs back to back (the spin and
// the sleep hand-offs both), after a re-init, and with more threads than items.
#include <doctest/doctest.h>

#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

#include "estimator/worker_pool.hpp"

using poleslam::estimator::WorkerPool;

namespace {

struct Job {
  std::vector<std::atomic<int32_t>>* hits;
  int32_t run;
};

void mark(void* ctx, int32_t b, int32_t e) {
  auto* job = static_cast<Job*>(ctx);
  for (int32_t i = b; i < e; ++i) (*job->hits)[i].fetch_add(job->run, std::memory_order_relaxed);
}

/// Runs `runs` jobs of n items; checks every item saw every run exactly once (the sum of run
/// numbers). Sleeps now and then so that workers also go through the condition variable.
void check_runs(WorkerPool& pool, int32_t n, int32_t runs) {
  std::vector<std::atomic<int32_t>> hits(n);
  for (auto& h : hits) h.store(0);
  for (int32_t r = 1; r <= runs; ++r) {
    Job job{&hits, r};
    pool.run(n, mark, &job);
    if (r % 97 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  const int32_t expect = runs * (runs + 1) / 2;
  int32_t wrong = 0;
  for (auto& h : hits) wrong += h.load() != expect ? 1 : 0;
  CHECK(wrong == 0);
}

}  // namespace

TEST_CASE("the worker pool covers every index exactly once per run") {
  for (int32_t threads : {1, 2, 3, 4}) {
    INFO("threads " << threads);
    WorkerPool pool;
    REQUIRE(pool.init(threads));
    check_runs(pool, 1000, 400);
    check_runs(pool, 3, 200);  // fewer items than threads: some ranges are empty
    // A second init restarts the workers; they must not pick up the previous job.
    REQUIRE(pool.init(threads));
    check_runs(pool, 257, 300);
  }
}

namespace {
std::atomic<int32_t> g_ranges{0};
void count_range(void*, int32_t, int32_t) {
  g_ranges.fetch_add(1);
}
}  // namespace

TEST_CASE("a re-initialised pool does not run the previous job again") {
  // Before the fix, new workers started from generation 0 while the counter stood at the old
  // value, so each ran the last job once more (in ParticleFilterCpu: a dangling lambda).
  WorkerPool pool;
  REQUIRE(pool.init(3));
  g_ranges.store(0);
  for (int32_t r = 0; r < 5; ++r) pool.run(30, count_range, nullptr);
  CHECK(g_ranges.load() == 15);  // three ranges per run
  REQUIRE(pool.init(3));
  std::this_thread::sleep_for(std::chrono::milliseconds(50));  // let the new workers start
  CHECK(g_ranges.load() == 15);
  pool.run(30, count_range, nullptr);
  CHECK(g_ranges.load() == 18);
}
