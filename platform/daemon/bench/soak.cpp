// poleslam-soak: the daemon's estimation path (platform/runtime + the CPU filter + reflector
// extraction) for a million scan steps on the simulator's raw beams, the lab hall driven lap
// after lap. A benchmark, not a test: it prints figures. Per window of steps: step latency
// p50/p99/max (the daemon's histogram), heap allocations inside the runtime's calls (operator
// new replaced in this executable; the simulator's own work is not counted), non-finite
// estimates, landmarks. Exit 1 when any allocation or non-finite estimate was seen.
//
//   poleslam-soak [--steps N] [--particles N] [--seed S] [--window N]
#include <time.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <new>
#include <string>

#include "daemon/daemon.hpp"
#include "estimator/particle_filter_cpu.hpp"
#include "pipeline/sim_setup.hpp"
#include "runtime/runtime.hpp"
#include "sim/simulator.hpp"

// The counting replacements of the global allocation functions the allocation tests use (one
// translation unit of this executable), with their self-check.
#include "fakes/counting_allocator.hpp"

namespace {

using namespace poleslam;

uint64_t now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<uint64_t>(ts.tv_sec) * 1000000000u + static_cast<uint64_t>(ts.tv_nsec);
}

struct FiniteSink final : runtime::Sink {
  void on_published(const runtime::Published& p) override {
    const estimator::Estimate& e = *p.estimate;
    if (!std::isfinite(e.pose.x_m) || !std::isfinite(e.pose.y_m) ||
        !std::isfinite(e.pose.theta_rad) || !std::isfinite(e.cov[0][0]))
      ++non_finite;
  }
  uint64_t non_finite = 0;
};

}  // namespace

int main(int argc, char** argv) {
  uint64_t steps = 1000000, window = 100000, seed = 1;
  int particles = 100;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    const unsigned long long v = std::strtoull(argv[i + 1], nullptr, 10);
    if (a == "--steps") {
      steps = v;
    } else if (a == "--particles") {
      particles = static_cast<int>(v);
    } else if (a == "--seed") {
      seed = v;
    } else if (a == "--window") {
      window = v > 0 ? v : 1;
    } else {
      std::fprintf(stderr,
                   "usage: poleslam-soak [--steps N] [--particles N] [--seed S] [--window N]\n");
      return 2;
    }
  }
  if (!counting_allocator_sees_new()) {
    std::fprintf(stderr, "poleslam-soak: the allocation counter does not see operator new\n");
    return 1;
  }
  const sim::WorldConfig world = sim::default_world();
  estimator::FilterConfig fc = pipeline::filter_config_for_world(world);
  fc.particles = particles;
  fc.seed = seed;
  auto sim = std::make_unique<sim::Simulator>(world, seed);
  sim::SimTick t;
  if (!sim->next(&t)) return 1;
  fc.initial_pose.x_m = static_cast<float>(t.truth_x_m);
  fc.initial_pose.y_m = static_cast<float>(t.truth_y_m);
  fc.initial_pose.theta_rad = static_cast<float>(t.truth_theta_rad);
  estimator::ParticleFilterCpu filter;
  if (filter.init(fc) != estimator::Status::kOk) return 1;
  runtime::RuntimeConfig rc;
  rc.extraction = pipeline::reflector_config_for_world(world);
  FiniteSink sink;
  runtime::Runtime rt(&filter, rc, &sink);
  auto window_hist = std::make_unique<daemon::LatencyHistogram>();
  auto total_hist = std::make_unique<daemon::LatencyHistogram>();

  uint64_t done = 0, offset_us = 0, laps = 0, last_stamp = 0;
  long window_alloc = 0;
  g_allocations = 0;  // the self-check counted one
  const uint64_t t_start = now_ns();
  std::printf("poleslam-soak: %llu scan steps, %d particles, window %llu\n",
              static_cast<unsigned long long>(steps), particles,
              static_cast<unsigned long long>(window));
  while (done < steps) {
    if (!sim->next(&t)) {
      // Lap done (a closed path ends where it starts): drive it again, the clock continuing.
      offset_us = last_stamp;
      sim = std::make_unique<sim::Simulator>(world, seed + ++laps);
      if (!sim->next(&t)) return 1;
    }
    last_stamp = offset_us + t.stamp_us;
    const long a0 = g_allocations.load();
    g_counting.store(true);
    rt.on_wheels(last_stamp, t.left_increment_rad, t.right_increment_rad);
    g_counting.store(false);
    if (!t.has_scan) {
      window_alloc += g_allocations.load() - a0;
      continue;
    }
    const hal::ScanFrame& frame = sim->scan();
    g_counting.store(true);
    const uint64_t s0 = now_ns();
    rt.on_raw_scan(frame, last_stamp);
    const uint64_t us = (now_ns() - s0) / 1000u;
    g_counting.store(false);
    window_alloc += g_allocations.load() - a0;
    window_hist->add(us);
    total_hist->add(us);
    ++done;
    if (done % window == 0 || done == steps) {
      std::printf(
          "steps %9llu  p50 %5llu us  p99 %5llu us  max %6llu us  allocations %llu  "
          "non-finite %llu  landmarks %d  laps %llu\n",
          static_cast<unsigned long long>(done),
          static_cast<unsigned long long>(window_hist->quantile_us(0.5)),
          static_cast<unsigned long long>(window_hist->quantile_us(0.99)),
          static_cast<unsigned long long>(window_hist->max_us()),
          static_cast<unsigned long long>(window_alloc),
          static_cast<unsigned long long>(sink.non_finite), filter.estimate().landmark_count,
          static_cast<unsigned long long>(laps));
      std::fflush(stdout);
      window_hist = std::make_unique<daemon::LatencyHistogram>();
      window_alloc = 0;
    }
  }
  const double wall_s = static_cast<double>(now_ns() - t_start) * 1e-9;
  const long allocs = g_allocations.load();
  std::printf(
      "{\"steps\":%llu,\"particles\":%d,\"wall_s\":%.1f,\"p50_us\":%llu,\"p99_us\":%llu,"
      "\"max_us\":%llu,\"allocations_after_init\":%llu,\"non_finite\":%llu,\"laps\":%llu,"
      "\"rejected_scans\":%llu}\n",
      static_cast<unsigned long long>(done), particles, wall_s,
      static_cast<unsigned long long>(total_hist->quantile_us(0.5)),
      static_cast<unsigned long long>(total_hist->quantile_us(0.99)),
      static_cast<unsigned long long>(total_hist->max_us()),
      static_cast<unsigned long long>(allocs), static_cast<unsigned long long>(sink.non_finite),
      static_cast<unsigned long long>(laps),
      static_cast<unsigned long long>(rt.stats().rejected_scans));
  return allocs == 0 && sink.non_finite == 0 ? 0 : 1;
}
