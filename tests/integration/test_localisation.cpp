// Localisation on a saved map of the simulated world (issue 12, "What it must show"): a SLAM run
// maps the world, the map goes through the map file format (encode, decode), and
// estimator::Localizer runs on it. Tracking: pose RMSE <= 2 cm over seeds 1-5. Global
// localisation (unknown start): converges within a bound measured over seeds, on the truth.
//
// The default world's poles and path are symmetric under a half turn about the hall's centre
// (10 m, 6 m): from an unknown start no pole map can tell the pose from its twin. The global test
// therefore runs on the default world with two poles moved (2: (5, 1.5) -> (6, 1.5) and 16:
// (12, 6) -> (12, 5)), and checks on the default world itself only that a converged estimate is
// the truth or its twin.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "estimator/localizer.hpp"
#include "mapio/map_file.hpp"
#include "sim_run.hpp"

using namespace poleslam;

namespace {

#if defined(__SANITIZE_ADDRESS__)
const uint64_t kSeeds[] = {1};
#else
const uint64_t kSeeds[] = {1, 2, 3, 4, 5};
#endif
constexpr int kGlobalParticles = 20000;
// Measured on the moved-pole world, 20,000 particles, seeds 1-10: median 0.65 s, worst 1.0 s
// (docs/localisation.md). The bound leaves margin for other seeds.
constexpr double kGlobalBoundS = 3.0;

/// A SLAM run (fastslam1, 1,000 particles, seed 1) of `world`, saved and read back as a map file
/// would be: the poles the localiser gets.
std::vector<estimator::SiteLandmark> saved_map_of(const sim::WorldConfig& world) {
  estimator::FilterConfig cfg = pipeline::filter_config_for_world(world);
  cfg.initial_pose = test::first_truth_pose(world, 1);
  estimator::ParticleFilterCpu slam;
  REQUIRE(slam.init(cfg) == estimator::Status::kOk);
  (void)test::drive_filter(world, &slam, 1, 0, [](const sim::SimTick&) {});
  std::string text, err;
  REQUIRE_MESSAGE(mapio::encode_map(mapio::map_from_filter(slam, "slam"), &text, &err), err);
  mapio::PoleMap back;
  REQUIRE_MESSAGE(mapio::decode_map(text, "slam.map", &back, &err), err);
  return mapio::site_landmarks(back);
}

struct GlobalRun {
  bool converged = false;
  double time_s = 0.0;      ///< from the first step to the first converged update
  double err_m = 0.0;       ///< position error at the end of the window
  double twin_err_m = 0.0;  ///< error against the truth's half-turn twin about (10, 6)
};

GlobalRun run_global(const sim::WorldConfig& world, const std::vector<estimator::SiteLandmark>& map,
                     uint64_t seed, int scans) {
  estimator::FilterConfig cfg = pipeline::filter_config_for_world(world);
  cfg.particles = kGlobalParticles;
  cfg.seed = seed;
  cfg.localisation.global_start = true;
  estimator::Localizer loc;
  REQUIRE(loc.init(cfg) == estimator::Status::kOk);
  REQUIRE(loc.set_map(map.data(), static_cast<int32_t>(map.size())) == estimator::Status::kOk);
  REQUIRE(loc.state().global);
  GlobalRun g;
  sim::SimTick last{};
  (void)test::drive_filter(world, &loc, seed, scans, [&](const sim::SimTick& t) { last = t; });
  const estimator::LocalizerState& s = loc.state();
  g.converged = s.ever_converged && s.converged;
  g.time_s = static_cast<double>(s.converged_stamp_us - s.start_stamp_us) * 1e-6;
  const estimator::Pose2 p = loc.estimate().pose;
  g.err_m = std::hypot(p.x_m - last.truth_x_m, p.y_m - last.truth_y_m);
  g.twin_err_m = std::hypot(p.x_m - (20.0 - last.truth_x_m), p.y_m - (12.0 - last.truth_y_m));
  return g;
}

}  // namespace

TEST_CASE("localisation on a saved map of the default world: pose RMSE <= 2 cm (seeds 1-5)") {
  const sim::WorldConfig world = sim::default_world();
  const auto map = saved_map_of(world);
  REQUIRE(map.size() == world.poles.size());
  for (uint64_t seed : kSeeds) {
    estimator::FilterConfig cfg = pipeline::filter_config_for_world(world);
    cfg.seed = seed;
    cfg.initial_pose = test::first_truth_pose(world, seed);
    estimator::Localizer loc;
    REQUIRE(loc.init(cfg) == estimator::Status::kOk);
    REQUIRE(loc.set_map(map.data(), static_cast<int32_t>(map.size())) == estimator::Status::kOk);
    const test::SimOutcome r = test::drive_filter(world, &loc, seed, 0, [](const sim::SimTick&) {});
    INFO("seed " << seed << ": pose RMSE " << r.trajectory.pose_rmse_m << " max "
                 << r.trajectory.max_error_m);
    CHECK(r.trajectory.count > 1000);
    CHECK(r.trajectory.pose_rmse_m <= 0.02);
    CHECK(loc.state().converged);
    CHECK(loc.site_map().count() == static_cast<int32_t>(map.size()));
  }
}

TEST_CASE("global localisation on a saved map converges on the truth within the bound") {
  sim::WorldConfig world = sim::default_world();
  REQUIRE(world.poles.size() == 16);
  REQUIRE(world.poles[1].id == 2);
  REQUIRE(world.poles[15].id == 16);
  world.poles[1].centre.x_m = 6.0;  // break the half-turn symmetry
  world.poles[15].centre.y_m = 5.0;
  const auto map = saved_map_of(world);
  for (uint64_t seed : kSeeds) {
    const GlobalRun g = run_global(world, map, seed, 150);
    INFO("seed " << seed << ": converged " << g.converged << " after " << g.time_s
                 << " s, final error " << g.err_m << " m");
    CHECK(g.converged);
    CHECK(g.time_s <= kGlobalBoundS);
    CHECK(g.err_m < 0.05);
  }
}

TEST_CASE("a global start learns no odometry scale error from its search, and then tracks") {
  // Seed 3 of the moved-pole world: before the localiser calibrated its odometry only against a
  // converged estimate, the window that opened during the search taught a 2.5 % distance scale
  // error and the track drifted 5-15 cm between poles from about 21 s on (docs/localisation.md).
  sim::WorldConfig world = sim::default_world();
  world.poles[1].centre.x_m = 6.0;
  world.poles[15].centre.y_m = 5.0;
  const auto map = saved_map_of(world);
  estimator::FilterConfig cfg = pipeline::filter_config_for_world(world);
  cfg.particles = kGlobalParticles;
  cfg.seed = 3;
  cfg.localisation.global_start = true;
  estimator::Localizer loc;
  REQUIRE(loc.init(cfg) == estimator::Status::kOk);
  REQUIRE(loc.set_map(map.data(), static_cast<int32_t>(map.size())) == estimator::Status::kOk);
  double max_err_m = 0.0;
  uint64_t tracked_from_us = 0;
  (void)test::drive_filter(world, &loc, 3, 350, [&](const sim::SimTick& t) {
    const estimator::LocalizerState& s = loc.state();
    // Scored from 2 s after the first convergence (the search and the settling are not tracking).
    if (s.ever_converged && tracked_from_us == 0) tracked_from_us = s.converged_stamp_us + 2000000;
    if (tracked_from_us == 0 || t.stamp_us < tracked_from_us) return;
    const estimator::Pose2 p = loc.estimate().pose;
    max_err_m = std::max(max_err_m, std::hypot(p.x_m - t.truth_x_m, p.y_m - t.truth_y_m));
  });
  const estimator::Estimate& e = loc.estimate();
  INFO("distance scale " << e.odometry_distance_scale << ", turn scale " << e.odometry_turn_scale
                         << ", max error after converging " << max_err_m << " m");
  REQUIRE(tracked_from_us != 0);
  // The world's wheels have no radius error: the learnt factors stay near 1.
  CHECK(std::fabs(e.odometry_distance_scale - 1.0f) < 0.01f);
  CHECK(std::fabs(e.odometry_turn_scale - 1.0f) < 0.01f);
  CHECK(max_err_m < 0.04);
  CHECK(loc.state().converged);
}

TEST_CASE("global localisation on the symmetric default world: the truth or its twin") {
  const sim::WorldConfig world = sim::default_world();
  const auto map = saved_map_of(world);
  int converged = 0;
  for (uint64_t seed : {1u, 3u}) {
    const GlobalRun g = run_global(world, map, seed, 100);
    converged += g.converged ? 1 : 0;
    INFO("seed " << seed << ": converged " << g.converged << ", error " << g.err_m
                 << " m, against the twin " << g.twin_err_m << " m");
    // Either hypothesis explains every scan; a converged cloud sits on one of them.
    if (g.converged) CHECK((g.err_m < 0.05 || g.twin_err_m < 0.1));
  }
  CHECK(converged > 0);
}
