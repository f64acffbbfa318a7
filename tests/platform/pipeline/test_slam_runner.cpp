// SlamRunner: when estimates are recorded (after scans; with a period, also between them).
#include <doctest/doctest.h>

#include <vector>

#include "eval/dead_reckoning.hpp"
#include "mrclam/dataset.hpp"
#include "pipeline/slam_runner.hpp"

using namespace poleslam;

namespace {

/// 1 m/s straight ahead: twists every 10 ms for 3 s, a scan at 1.005 s (between two twists)
/// and one at 2.51 s (at the time of a twist, before it).
std::vector<eval::TimedPose> run(uint64_t period_us) {
  eval::DeadReckoning dr;
  REQUIRE(dr.init(estimator::FilterConfig{}) == estimator::Status::kOk);
  pipeline::SlamRunner runner(&dr);
  runner.set_estimate_period_us(period_us);
  estimator::Scan scan;
  for (uint64_t t = 0; t <= 3000000; t += 10000) {
    if (t == 2510000) {
      scan.stamp_us = t;
      runner.on_scan(scan);
    }
    runner.on_twist(t, 1.0, 0.0);
    if (t == 1000000) {
      scan.stamp_us = 1005000;
      runner.on_scan(scan);
    }
  }
  runner.finish();
  return runner.estimates();
}

}  // namespace

TEST_CASE("by default the runner records one pose per scan") {
  const std::vector<eval::TimedPose> e = run(0);
  REQUIRE(e.size() == 2);
  CHECK(e[0].stamp_us == 1005000);
  CHECK(e[0].x_m == doctest::Approx(1.005));
  CHECK(e[1].stamp_us == 2510000);
  CHECK(e[1].x_m == doctest::Approx(2.51));
}

TEST_CASE("with a period it also records between scans, one pose per stamp, in time order") {
  const std::vector<eval::TimedPose> e = run(500000);
  // The runtime's odometry-only steps: at the first input 0.5 s or more after the last
  // published pose (or the start), plus the two scans; the 2.51 s scan's update replaces the
  // pose its own odometry-only step published at that instant.
  std::vector<uint64_t> stamps;
  for (const eval::TimedPose& p : e) stamps.push_back(p.stamp_us);
  const std::vector<uint64_t> want = {500000, 1000000, 1005000, 1510000, 2010000, 2510000};
  CHECK(stamps == want);
  for (const eval::TimedPose& p : e) {
    CAPTURE(p.stamp_us);
    CHECK(p.x_m == doctest::Approx(static_cast<double>(p.stamp_us) * 1e-6));
  }
}

TEST_CASE("every setting the MRCLAM adapter ships is a known setting with a valid value") {
  std::vector<logio::ParamRecord> settings;
  std::string err;
  REQUIRE_MESSAGE(mrclam::dataset_settings(&settings, &err), err);
  REQUIRE_FALSE(settings.empty());
  estimator::FilterConfig cfg;
  for (const logio::ParamRecord& p : settings) {
    CAPTURE(p.name);
    bool known = false;
    CHECK_MESSAGE(pipeline::apply_param(p.name, p.value, &cfg, &known, &err), err);
    CHECK(known);
  }
  const char* why = nullptr;
  CHECK_MESSAGE(estimator::validate(cfg, &why) == estimator::Status::kOk, (why ? why : ""));
  CHECK(cfg.sensor.sigma_range_m != estimator::FilterConfig{}.sensor.sigma_range_m);
}
