// Runs the simulated robot through the product pipeline exactly as `poleslam sim` does.
#pragma once

#include <cstdint>
#include <vector>

#include "estimator/particle_filter_cpu.hpp"
#include "estimator/reflector_extraction.hpp"
#include "eval/score.hpp"
#include "pipeline/sim_setup.hpp"
#include "pipeline/slam_runner.hpp"
#include "sim/simulator.hpp"

namespace poleslam::test {

struct SimOutcome {
  eval::TrajectoryScore trajectory;
  eval::MapScore map;
  estimator::Estimate last;
};

/// The simulated robot's first truth pose for `seed` (where the map frame starts).
inline estimator::Pose2 first_truth_pose(const sim::WorldConfig& world, uint64_t seed) {
  sim::Simulator simulator(world, seed);
  sim::SimTick tick;
  if (!simulator.next(&tick)) return {};
  return estimator::Pose2{static_cast<float>(tick.truth_x_m), static_cast<float>(tick.truth_y_m),
                          static_cast<float>(tick.truth_theta_rad)};
}

/// Drives an initialised `filter` through the world as `poleslam sim` does, scoring the poses.
/// Stops after `max_scans` scans (0: the whole path). `after_scan(tick)` runs after each scan.
template <typename AfterScan>
inline SimOutcome drive_filter(const sim::WorldConfig& world, estimator::Filter* filter,
                               uint64_t seed, int max_scans, AfterScan after_scan) {
  const estimator::ReflectorConfig refl = pipeline::reflector_config_for_world(world);
  sim::Simulator simulator(world, seed);
  sim::SimTick tick;
  SimOutcome out;
  if (!simulator.next(&tick)) return out;
  pipeline::SlamRunner runner(filter);
  std::vector<uint8_t> reflective(hal::ScanFrame::kMaxBeams), valid(hal::ScanFrame::kMaxBeams);
  estimator::Scan scan;
  estimator::ReflectorStats rs;
  int scans = 0;
  runner.on_truth(tick.stamp_us, tick.truth_x_m, tick.truth_y_m, tick.truth_theta_rad);
  while ((max_scans == 0 || scans < max_scans) && simulator.next(&tick)) {
    runner.on_odom(tick.stamp_us, tick.left_increment_rad, tick.right_increment_rad);
    runner.on_truth(tick.stamp_us, tick.truth_x_m, tick.truth_y_m, tick.truth_theta_rad);
    if (!tick.has_scan) continue;
    const auto view =
        pipeline::view_of(simulator.scan(), tick.stamp_us, reflective.data(), valid.data());
    (void)estimator::extract_reflectors(view, refl, &scan, &rs);
    scan.stamp_us = tick.stamp_us;
    runner.on_scan(scan);
    ++scans;
    after_scan(tick);
  }
  runner.finish();
  out.trajectory = eval::score_trajectory(eval::pair_by_time(runner.truths(), runner.estimates()));
  std::vector<eval::TrueLandmark> truth;
  for (const auto& p : world.poles) truth.push_back({p.id, p.centre.x_m, p.centre.y_m});
  out.last = filter->estimate();
  // The map a run reports (the site map), as `poleslam sim` scores it.
  out.map = eval::score_map(truth, eval::reported_map(*filter), nullptr);
  return out;
}

inline SimOutcome run_sim(const sim::WorldConfig& world, estimator::Mode mode, int particles,
                          uint64_t seed) {
  estimator::FilterConfig cfg = pipeline::filter_config_for_world(world);
  cfg.mode = mode;
  cfg.particles = particles;
  cfg.seed = seed;
  cfg.initial_pose = first_truth_pose(world, seed);
  estimator::ParticleFilterCpu filter;
  if (filter.init(cfg) != estimator::Status::kOk) return SimOutcome{};
  return drive_filter(world, &filter, seed, 0, [](const sim::SimTick&) {});
}

}  // namespace poleslam::test
