// The long parity run: 1,000 steps of the default simulated world (the laboratory hall, its
// scanner mount, false reflections, people) through the product's extraction, on the CPU and
// the CUDA backend in both modes. Particles, ancestors, Neff, resampling decisions and maps must
// be equal bit for bit at every step (tests/cuda/parity.hpp); only the weighted means carry a
// named tolerance. Skipped without a GPU.
#include <doctest/doctest.h>

#include <vector>

#include "estimator/reflector_extraction.hpp"
#include "parity.hpp"
#include "pipeline/sim_setup.hpp"
#include "pipeline/slam_runner.hpp"
#include "sim/simulator.hpp"

using namespace poleslam;
using estimator::Mode;

namespace {

struct Step {
  estimator::WheelInput wheels;
  estimator::Scan scan;
};

/// The first `scans` scans of the world as (summed wheel increments, extracted scan) steps, the
/// way pipeline::SlamRunner feeds the filter. *start: the true initial pose.
std::vector<Step> simulate(const sim::WorldConfig& world, uint64_t seed, int scans,
                           estimator::Pose2* start) {
  const estimator::ReflectorConfig refl = pipeline::reflector_config_for_world(world);
  sim::Simulator simulator(world, seed);
  sim::SimTick tick;
  std::vector<Step> out;
  REQUIRE(simulator.next(&tick));
  *start = estimator::Pose2{static_cast<float>(tick.truth_x_m), static_cast<float>(tick.truth_y_m),
                            static_cast<float>(tick.truth_theta_rad)};
  std::vector<uint8_t> reflective(hal::ScanFrame::kMaxBeams), valid(hal::ScanFrame::kMaxBeams);
  double left = 0.0;
  double right = 0.0;
  while (static_cast<int>(out.size()) < scans && simulator.next(&tick)) {
    left += tick.left_increment_rad;
    right += tick.right_increment_rad;
    if (!tick.has_scan) continue;
    Step s{};
    s.wheels =
        estimator::WheelInput{tick.stamp_us, static_cast<float>(left), static_cast<float>(right)};
    left = right = 0.0;
    const auto view =
        pipeline::view_of(simulator.scan(), tick.stamp_us, reflective.data(), valid.data());
    estimator::ReflectorStats rs;
    (void)estimator::extract_reflectors(view, refl, &s.scan, &rs);
    s.scan.stamp_us = tick.stamp_us;
    out.push_back(s);
  }
  return out;
}

}  // namespace

TEST_CASE("1,000 steps of the default world: the GPU equals the CPU bit for bit, every mode") {
  if (!test::gpu_available()) return;
  const sim::WorldConfig world = sim::default_world();
  estimator::Pose2 start;
  const std::vector<Step> steps = simulate(world, 1, 1000, &start);
  REQUIRE(steps.size() == 1000u);
  for (Mode mode : {Mode::kFastSlam1, Mode::kThesis, Mode::kFastSlam2}) {
    CAPTURE(static_cast<int>(mode));
    estimator::FilterConfig c = pipeline::filter_config_for_world(world);
    c.mode = mode;
    c.particles = 2000;  // 8 blocks, the last one partial
    c.seed = 3;
    c.threads = 2;
    c.initial_pose = start;
    estimator::ParticleFilterCpu cpu;
    cuda_backend::ParticleFilterCuda gpu;
    const test::Parity p = test::run_parity(&cpu, &gpu, c, steps);
    p.print(mode == Mode::kThesis      ? "default world, thesis"
            : mode == Mode::kFastSlam2 ? "default world, fastslam2"
                                       : "default world, fastslam1");
    CHECK(p.first_particle == "");
    CHECK(p.first_ancestor == "");
    CHECK(p.first_estimate == "");
    CHECK(p.mean_m < test::kCpuGpuMeanToleranceM);
    CHECK(p.heading_rad < test::kCpuGpuMeanHeadingToleranceRad);
    CHECK(p.cov_rel < test::kCpuGpuCovRelTolerance);
    CHECK(p.resamples > 0);
    CHECK(gpu.stats().resamples == cpu.stats().resamples);
    CHECK(gpu.stats().map_full_drops == cpu.stats().map_full_drops);
    CHECK(gpu.stats().map_full_evictions == cpu.stats().map_full_evictions);
    CHECK(gpu.stats().rejected_observations == cpu.stats().rejected_observations);
  }
}
