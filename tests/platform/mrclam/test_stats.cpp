// mrclam-stats on constructed data whose noise, mount and odometry errors are known.
#include <doctest/doctest.h>

#include <cmath>
#include <string>

#include "mrclam/stats.hpp"
#include "mrclam_synth.hpp"
#include "test_support.hpp"

using namespace poleslam;
using poleslam::test::TempDataset;

namespace {

mrclam::DatasetReport stats_of(const test::SynthOptions& so) {
  TempDataset d("stats");
  test::write_synthetic_robot(d, so);
  mrclam::DatasetOptions o;
  o.dir = d.dir();
  mrclam::DatasetReport r;
  std::string err;
  REQUIRE_MESSAGE(mrclam::compute_stats(o, mrclam::StatsOptions{}, &r, &err), err);
  return r;
}

}  // namespace

TEST_CASE("exact odometry and +-5 cm / +-10 mrad detections are measured as such") {
  test::SynthOptions so;
  const mrclam::DatasetReport r = stats_of(so);
  const mrclam::MeasurementStats& m = r.measurement;
  REQUIRE(m.detections > 100);
  CHECK(m.outliers == 0);
  // Alternating +-e has mean ~0 and standard deviation ~e.
  CHECK(std::fabs(m.range_m.mean) < 0.005);
  CHECK(m.range_m.sd == doctest::Approx(0.05).epsilon(0.02));
  CHECK(m.bearing_rad.sd == doctest::Approx(0.01).epsilon(0.02));
  CHECK(std::fabs(m.mount_x_m) < 0.01);
  // The commanded twist is the truth's motion: no drift, nothing systematic.
  const mrclam::MotionStats& o = r.motion;
  REQUIRE(o.windows.size() == 5);
  for (const mrclam::DriftWindow& w : o.windows) {
    CAPTURE(w.window_s);
    CHECK(w.heading_rms_rad < 1e-4);
    CHECK(w.position_rms_m < 1e-4);
    CHECK(w.twist_w_rel < 1e-3);
    CHECK(w.twist_w_per_v_rad_per_m < 1e-3);
  }
  CHECK(std::fabs(o.w_gain_error) < 1e-4);
  CHECK(std::fabs(o.v_gain_error) < 1e-4);
  CHECK(o.mean_dt_s == doctest::Approx(0.01).epsilon(1e-6));
  CHECK(o.effective_dt_s == doctest::Approx(0.01).epsilon(1e-6));
  CHECK(o.distance_m == doctest::Approx(6.0).epsilon(1e-3));
}

TEST_CASE("a camera 0.2 m ahead of the centre is found by the mount fit") {
  test::SynthOptions so;
  so.mount_x_m = 0.2;
  so.seconds = 300.0;
  const mrclam::DatasetReport r = stats_of(so);
  CHECK(r.measurement.mount_x_m == doctest::Approx(0.2).epsilon(0.05));
  CHECK(std::fabs(r.measurement.mount_y_m) < 0.01);
  // With the mount the residuals shrink back to the injected noise.
  CHECK(r.measurement.mount_range_sd_m == doctest::Approx(0.05).epsilon(0.05));
}

TEST_CASE("a commanded speed 10 % above the true one is a speed gain error of +0.10") {
  test::SynthOptions so;
  so.commanded_v_scale = 1.1;
  const mrclam::DatasetReport r = stats_of(so);
  CHECK(r.motion.v_gain_error == doctest::Approx(0.10).epsilon(0.03));
  CHECK(std::fabs(r.motion.w_gain_error) < 1e-3);
}

TEST_CASE("turn-rate noise of the filter's own model is recovered by the fit") {
  // GIVEN a true turn rate = commanded +- 0.1 rad/s, drawn per 10 ms input and held: the
  // filter's twist model with sigma_w = 0.1 rad/s at v = 0.1 m/s
  test::SynthOptions so;
  so.seconds = 600.0;
  so.turn_noise_radps = 0.1;
  const mrclam::DatasetReport r = stats_of(so);
  for (const mrclam::DriftWindow& w : r.motion.windows) {
    CAPTURE(w.window_s);
    CAPTURE(w.twist_w_rel);
    CAPTURE(w.twist_w_per_v_rad_per_m);
    // THEN the fitted sigma at the mean input (|w| = 0.1 rad/s, v = 0.1 m/s) is ~0.1
    const double sigma =
        w.twist_w_rel * 0.1 + w.twist_w_per_v_rad_per_m * 0.1 + r.motion.twist_w_abs_radps;
    CHECK(sigma == doctest::Approx(0.1).epsilon(0.25));
    CHECK(w.heading_nees == doctest::Approx(1.0).epsilon(0.2));
  }
}

TEST_CASE("turn-rate noise proportional to the turn rate is put on twist_w_rel") {
  // GIVEN true turn rate = commanded * (1 +- 0.5): sigma_w = 0.5 |w|, nothing per metre
  test::SynthOptions so;
  so.seconds = 600.0;
  so.turn_noise_rel = 0.5;
  const mrclam::DatasetReport r = stats_of(so);
  for (const mrclam::DriftWindow& w : r.motion.windows) {
    CAPTURE(w.window_s);
    CAPTURE(w.twist_w_per_v_rad_per_m);
    CHECK(w.twist_w_rel == doctest::Approx(0.5).epsilon(0.25));
    CHECK(w.twist_w_per_v_rad_per_m < 0.15);
  }
}

TEST_CASE("a drive that turns 0.2 s after the command: twist_delay_s measured as 0.2 s") {
  test::SynthOptions so;
  so.seconds = 120.0;
  const mrclam::DatasetReport none = stats_of(so);
  CHECK(none.motion.command_lag_s == doctest::Approx(0.0));
  CHECK(none.motion.command_lag_rms_radps < 1e-3);
  so.command_lag_s = 0.2;
  const mrclam::DatasetReport r = stats_of(so);
  CHECK(r.motion.command_lag_s == doctest::Approx(0.2).epsilon(0.06));
  CHECK(r.motion.command_lag_rms_radps < 1e-3);
  CHECK(r.motion.command_no_lag_rms_radps > 10.0 * r.motion.command_lag_rms_radps);
}

TEST_CASE("a robot without ground truth has no statistics") {
  TempDataset d("nostats");
  test::SynthOptions so;
  so.seconds = 5.0;
  so.write_truth = false;
  test::write_synthetic_robot(d, so);
  mrclam::DatasetOptions o;
  o.dir = d.dir();
  mrclam::DatasetReport r;
  std::string err;
  CHECK_FALSE(mrclam::compute_stats(o, mrclam::StatsOptions{}, &r, &err));
  CHECK(err.find("no ground truth") != std::string::npos);
}
