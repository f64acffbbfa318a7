// estimator::Localizer: tracking and global localisation on a fixed map larger than a SLAM
// particle's 20 slots, with a mounted scanner, clutter and misses; the grid index against a full
// scan of the map; determinism over thread counts; refused maps and inputs.
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "estimator/localizer.hpp"
#include "estimator/step_setup.hpp"
#include "fakes/synthetic_world.hpp"

using namespace poleslam;
using namespace poleslam::estimator;

namespace {

/// `n` x `n` poles `spacing` apart from (0, 0), each nudged (seeded) so the map is not a perfect
/// lattice.
std::vector<SiteLandmark> grid_map(int n, double spacing, uint64_t seed, double jitter_m) {
  test::TestRng rng(seed);
  std::vector<SiteLandmark> out;
  for (int iy = 0; iy < n; ++iy) {
    for (int ix = 0; ix < n; ++ix) {
      SiteLandmark l;
      l.x_m = static_cast<float>(ix * spacing + jitter_m * (rng.uniform() - 0.5));
      l.y_m = static_cast<float>(iy * spacing + jitter_m * (rng.uniform() - 0.5));
      l.cov_xx = l.cov_yy = 1e-4f;
      l.id = static_cast<int32_t>(out.size());
      out.push_back(l);
    }
  }
  return out;
}

struct Drive {
  double cx = 13.5, cy = 13.5, radius = 6.0;  // a circle inside the map
  double speed = 0.5, dt = 0.1;
  double mount_x = 0.2, mount_y = 0.05, mount_yaw = 0.1;
  double sigma_r = 0.01, sigma_b = 0.003, max_range = 8.0;
  double miss_prob = 0.0;    ///< each visible pole is missed with this probability
  int clutter_per_scan = 0;  ///< stray reflectors anywhere in the field
};

struct Step {
  WheelInput wheels;
  Scan scan;
  double x, y, theta;
};

/// The robot drives the circle counter-clockwise from its bottom point; observations are in the
/// scanner frame (mounted as `d` says), with noise, misses and clutter.
std::vector<Step> drive(const Drive& d, const std::vector<SiteLandmark>& map, int steps,
                        uint64_t seed) {
  test::TestRng rng(seed);
  std::vector<Step> out;
  const double omega = d.speed / d.radius;
  const double wheel_r = 0.10, track = 0.53;
  for (int i = 1; i <= steps; ++i) {
    Step s{};
    const double ds = d.speed * d.dt;
    const double dth = omega * d.dt;
    s.wheels.stamp_us = static_cast<uint64_t>(i) * 100000u;
    s.wheels.left_rad = static_cast<float>((ds - 0.5 * track * dth) / wheel_r);
    s.wheels.right_rad = static_cast<float>((ds + 0.5 * track * dth) / wheel_r);
    const double t = i * d.dt * omega;
    s.x = d.cx + d.radius * std::sin(t);
    s.y = d.cy - d.radius * std::cos(t);
    s.theta = std::atan2(std::sin(t), std::cos(t));
    const double sx = s.x + std::cos(s.theta) * d.mount_x - std::sin(s.theta) * d.mount_y;
    const double sy = s.y + std::sin(s.theta) * d.mount_x + std::cos(s.theta) * d.mount_y;
    const double sth = s.theta + d.mount_yaw;
    s.scan.stamp_us = s.wheels.stamp_us;
    for (const SiteLandmark& l : map) {
      const double dx = l.x_m - sx;
      const double dy = l.y_m - sy;
      const double r = std::hypot(dx, dy);
      double b = std::atan2(dy, dx) - sth;
      b = std::atan2(std::sin(b), std::cos(b));
      if (r > d.max_range || r < 0.2 || std::fabs(b) > units::kHalfPi) continue;
      if (rng.uniform() < d.miss_prob) continue;
      if (s.scan.count >= kMaxObservations) break;
      Observation& o = s.scan.obs[s.scan.count++];
      o.range_m = static_cast<float>(r + d.sigma_r * rng.normal());
      o.bearing_rad = static_cast<float>(b + d.sigma_b * rng.normal());
    }
    for (int c = 0; c < d.clutter_per_scan && s.scan.count < kMaxObservations; ++c) {
      Observation& o = s.scan.obs[s.scan.count++];
      o.range_m = static_cast<float>(0.5 + 7.0 * rng.uniform());
      o.bearing_rad = static_cast<float>(units::kPi * (rng.uniform() - 0.5));
    }
    out.push_back(s);
  }
  return out;
}

FilterConfig config_for(const Drive& d, const Step& start, int particles) {
  FilterConfig c;
  c.particles = particles;
  c.sensor.mount_x_m = static_cast<float>(d.mount_x);
  c.sensor.mount_y_m = static_cast<float>(d.mount_y);
  c.sensor.mount_yaw_rad = static_cast<float>(d.mount_yaw);
  c.sensor.sigma_range_m = 0.015f;
  c.sensor.sigma_bearing_rad = 0.0045f;
  c.initial_pose = Pose2{static_cast<float>(start.x), static_cast<float>(start.y),
                         static_cast<float>(start.theta)};
  c.initial_sigma_xy_m = 0.02f;
  c.initial_sigma_theta_rad = 0.01f;
  return c;
}

double pos_err(const Estimate& e, const Step& s) {
  return std::hypot(e.pose.x_m - s.x, e.pose.y_m - s.y);
}

struct Track {
  double rmse_m = 0.0;
  double worst_m = 0.0;
};

Track run(Localizer* f, const std::vector<Step>& data, size_t skip = 0) {
  double sum = 0.0;
  Track t;
  size_t n = 0;
  for (size_t i = 0; i < data.size(); ++i) {
    REQUIRE(f->predict(data[i].wheels) == Status::kOk);
    REQUIRE(f->update(data[i].scan) == Status::kOk);
    if (i < skip) continue;
    const double e = pos_err(f->estimate(), data[i]);
    sum += e * e;
    t.worst_m = e > t.worst_m ? e : t.worst_m;
    ++n;
  }
  t.rmse_m = n > 0 ? std::sqrt(sum / n) : 0.0;
  return t;
}

}  // namespace

TEST_CASE("localizer: tracks on a 100-pole map with a mounted scanner") {
  const auto map = grid_map(10, 3.0, 1, 0.6);
  Drive d;
  for (uint64_t seed : {1u, 2u, 3u}) {
    const auto data = drive(d, map, 600, seed);
    // The start is the pose just before the first step (the bottom of the circle).
    Step start{};
    start.x = d.cx;
    start.y = d.cy - d.radius;
    start.theta = 0.0;
    Localizer f;
    FilterConfig c = config_for(d, start, 500);
    c.seed = seed;
    REQUIRE(f.init(c) == Status::kOk);
    REQUIRE(f.set_map(map.data(), static_cast<int32_t>(map.size())) == Status::kOk);
    CHECK(f.state().map_poles == 100);
    CHECK(f.site_map().count() == 100);
    const Track t = run(&f, data);
    INFO("seed " << seed << " rmse " << t.rmse_m << " worst " << t.worst_m);
    CHECK(t.rmse_m < 0.03);
    CHECK(t.worst_m < 0.10);
    CHECK(f.state().converged);
    // Nearly every observation of a clean scan matched a pole.
    const auto& k = f.localizer_stats();
    CHECK(k.matched_observations > 0.98 * static_cast<double>(k.observations));
  }
}

TEST_CASE("localizer: a wrong mount is worse than the right one (the mount applies)") {
  const auto map = grid_map(10, 3.0, 1, 0.6);
  Drive d;
  const auto data = drive(d, map, 400, 5);
  Step start{};
  start.x = d.cx;
  start.y = d.cy - d.radius;
  Localizer right, wrong;
  FilterConfig c = config_for(d, start, 300);
  REQUIRE(right.init(c) == Status::kOk);
  c.sensor.mount_x_m = 0.0f;
  c.sensor.mount_y_m = 0.0f;
  c.sensor.mount_yaw_rad = 0.0f;
  REQUIRE(wrong.init(c) == Status::kOk);
  REQUIRE(right.set_map(map.data(), 100) == Status::kOk);
  REQUIRE(wrong.set_map(map.data(), 100) == Status::kOk);
  const Track a = run(&right, data);
  const Track b = run(&wrong, data);
  INFO("right mount " << a.rmse_m << " wrong " << b.rmse_m);
  CHECK(a.rmse_m < 0.03);
  CHECK(b.rmse_m > 2.0 * a.rmse_m);
}

TEST_CASE("localizer: clutter and missed poles do not break tracking") {
  const auto map = grid_map(10, 3.0, 2, 0.6);
  Drive d;
  d.miss_prob = 0.3;
  d.clutter_per_scan = 3;
  const auto data = drive(d, map, 600, 11);
  Step start{};
  start.x = d.cx;
  start.y = d.cy - d.radius;
  Localizer f;
  REQUIRE(f.init(config_for(d, start, 500)) == Status::kOk);
  REQUIRE(f.set_map(map.data(), static_cast<int32_t>(map.size())) == Status::kOk);
  const Track t = run(&f, data);
  const auto& k = f.localizer_stats();
  INFO("rmse " << t.rmse_m << " worst " << t.worst_m << " outliers " << k.outlier_observations
               << " / " << k.observations);
  CHECK(t.rmse_m < 0.04);
  CHECK(t.worst_m < 0.15);
  // The clutter shows as the best particle's outliers: about 3 per scan.
  CHECK(k.outlier_observations > 2.5 * data.size());
  CHECK(k.outlier_observations < 4.0 * data.size());
}

TEST_CASE("localizer: global localisation from an unknown start converges on the truth") {
  const auto map = grid_map(6, 4.0, 3, 2.5);  // 36 poles, irregular enough to be unambiguous
  Drive d;
  d.cx = 10.0;
  d.cy = 10.0;
  d.radius = 5.0;
  d.mount_x = d.mount_y = d.mount_yaw = 0.0;
  for (uint64_t seed : {1u, 2u, 3u}) {
    const auto data = drive(d, map, 300, seed);
    Step start{};
    Localizer f;
    FilterConfig c = config_for(d, start, 20000);
    c.seed = seed;
    c.localisation.global_start = true;
    REQUIRE(f.init(c) == Status::kOk);
    REQUIRE(f.set_map(map.data(), static_cast<int32_t>(map.size())) == Status::kOk);
    CHECK(f.state().global);
    CHECK_FALSE(f.state().converged);
    int converged_at = -1;
    for (size_t i = 0; i < data.size(); ++i) {
      REQUIRE(f.predict(data[i].wheels) == Status::kOk);
      REQUIRE(f.update(data[i].scan) == Status::kOk);
      if (converged_at < 0 && f.state().converged) converged_at = static_cast<int>(i);
    }
    INFO("seed " << seed << " converged at scan " << converged_at << ", final error "
                 << pos_err(f.estimate(), data.back()));
    REQUIRE(converged_at >= 0);
    CHECK(converged_at < 100);
    CHECK(f.state().ever_converged);
    CHECK(f.state().updates_to_converge == converged_at + 1);
    // On the truth, not merely tight: the error of a wrong place would be metres.
    CHECK(pos_err(f.estimate(), data.back()) < 0.10);
  }
}

TEST_CASE("localizer: the grid finds the pole a full scan of the map finds") {
  const auto map = grid_map(12, 2.0, 4, 1.5);
  FilterConfig c;
  c.particles = 1;
  Localizer f;
  REQUIRE(f.init(c) == Status::kOk);
  REQUIRE(f.set_map(map.data(), static_cast<int32_t>(map.size())) == Status::kOk);
  // The view the filter weighs against, rebuilt from its own map (site_map is in input order,
  // the grid sorted by cell): compare nearest distances, not indices.
  test::TestRng rng(9);
  int checked = 0, found = 0;
  for (int k = 0; k < 2000; ++k) {
    const float wx = static_cast<float>(-3.0 + 28.0 * rng.uniform());
    const float wy = static_cast<float>(-3.0 + 28.0 * rng.uniform());
    const float var = static_cast<float>(0.0004 + 0.05 * rng.uniform());
    const float gate = 9.2f;
    // Brute force over the input map.
    float best = gate;
    for (const SiteLandmark& l : map) {
      const float ex = wx - l.x_m, ey = wy - l.y_m;
      const float sxx = var + l.cov_xx, syy = var + l.cov_yy;
      const float d2 = (syy * ex * ex + sxx * ey * ey) / (sxx * syy);
      best = d2 < best ? d2 : best;
    }
    // The filter's: one observation at range 0 straight ahead of a scanner placed at (wx, wy).
    int32_t pole = -1;
    const float got = loc_nearest_pole(f.map_view(), wx, wy, var, 0.0f, var, gate, &pole);
    ++checked;
    found += pole >= 0;
    CHECK(got == doctest::Approx(best).epsilon(1e-5));
  }
  CHECK(checked == 2000);
  CHECK(found > 100);  // the test met poles, not only empty space
}

TEST_CASE("localizer: bit-identical for 1 and 3 threads, and for the same seed twice") {
  const auto map = grid_map(10, 3.0, 5, 0.6);
  Drive d;
  d.clutter_per_scan = 1;
  const auto data = drive(d, map, 200, 4);
  Step start{};
  start.x = d.cx;
  start.y = d.cy - d.radius;
  std::vector<std::vector<LocParticle>> clouds;
  std::vector<Estimate> ests;
  for (int threads : {1, 3, 3}) {
    Localizer f;
    FilterConfig c = config_for(d, start, 3000);  // several reduction blocks
    c.threads = threads;
    REQUIRE(f.init(c) == Status::kOk);
    REQUIRE(f.set_map(map.data(), static_cast<int32_t>(map.size())) == Status::kOk);
    (void)run(&f, data);
    clouds.emplace_back(f.particles(), f.particles() + f.particle_count());
    ests.push_back(f.estimate());
    CHECK(f.stats().resamples > 0);
  }
  for (size_t k = 1; k < clouds.size(); ++k) {
    CHECK(std::memcmp(clouds[0].data(), clouds[k].data(), clouds[0].size() * sizeof(LocParticle)) ==
          0);
    CHECK(std::memcmp(&ests[0].pose, &ests[k].pose, sizeof(Pose2)) == 0);
    CHECK(std::memcmp(ests[0].cov, ests[k].cov, sizeof ests[0].cov) == 0);
  }
}

TEST_CASE("localizer: bad maps and bad inputs are refused with a status and counted") {
  FilterConfig c;
  c.particles = 64;
  c.localisation.map_capacity = 50;
  Localizer f;
  auto map = grid_map(5, 3.0, 6, 0.0);  // 25 poles
  CHECK(f.set_map(map.data(), 25) == Status::kNotInitialized);
  CHECK(f.update(Scan{}) == Status::kNotInitialized);
  REQUIRE(f.init(c) == Status::kOk);
  CHECK(f.reset_global() == Status::kInvalidArgument);  // no map yet
  REQUIRE(f.set_map(map.data(), 25) == Status::kOk);

  // A NaN pole, a negative variance, more poles than the capacity: refused, the map kept.
  auto bad = map;
  bad[7].x_m = std::nanf("");
  CHECK(f.set_map(bad.data(), 25) == Status::kInvalidArgument);
  bad = map;
  bad[3].cov_yy = -1.0f;
  CHECK(f.set_map(bad.data(), 25) == Status::kInvalidArgument);
  const auto big = grid_map(8, 3.0, 6, 0.0);  // 64 > 50
  CHECK(f.set_map(big.data(), 64) == Status::kCapacity);
  CHECK(f.set_map(nullptr, 3) == Status::kInvalidArgument);
  CHECK(f.localizer_stats().rejected_maps == 4);
  CHECK(f.state().map_poles == 25);
  CHECK(f.site_map().count() == 25);

  // NaN and absurd inputs: refused, counted, the estimate untouched.
  const Estimate before = f.estimate();
  WheelInput w;
  w.left_rad = std::nanf("");
  CHECK(f.predict(w) == Status::kInvalidArgument);
  TwistInput t;
  t.dt_s = -1.0f;
  CHECK(f.predict(t) == Status::kInvalidArgument);
  Scan s;
  s.count = -1;
  CHECK(f.update(s) == Status::kInvalidArgument);
  CHECK(f.stats().rejected_inputs == 3);
  CHECK(std::memcmp(&before.pose, &f.estimate().pose, sizeof(Pose2)) == 0);
  // NaN observations are skipped and counted; the rest of the scan is used.
  s.count = 3;
  s.obs[0] = Observation{std::nanf(""), 0.1f, -1};
  s.obs[1] = Observation{2.0f, std::nanf(""), -1};
  s.obs[2] = Observation{3.0f, 0.2f, -1};
  CHECK(f.update(s) == Status::kOk);
  CHECK(f.stats().rejected_observations == 2);
  CHECK(f.localizer_stats().observations == 1);
  // A NaN setting is refused at init.
  Localizer g;
  FilterConfig nan_cfg = c;
  nan_cfg.localisation.outlier_log_likelihood = std::nanf("");
  CHECK(g.init(nan_cfg) == Status::kInvalidArgument);
  CHECK(f.reset(Pose2{std::nanf(""), 0.0f, 0.0f}) == Status::kInvalidArgument);
}

TEST_CASE("localizer: an observation explains a pole by -d2/2, clutter costs exactly the floor") {
  std::vector<SiteLandmark> map(2);
  map[0].x_m = 3.0f;
  map[0].y_m = 0.0f;
  map[1].x_m = 0.0f;
  map[1].y_m = 4.0f;
  map[0].cov_xx = map[0].cov_yy = map[1].cov_xx = map[1].cov_yy = 1e-4f;
  FilterConfig c;
  c.particles = 1;
  c.sensor.sigma_range_m = 0.02f;
  c.sensor.sigma_bearing_rad = 0.005f;
  c.localisation.outlier_log_likelihood = -3.0f;
  Localizer f;
  REQUIRE(f.init(c) == Status::kOk);
  REQUIRE(f.set_map(map.data(), 2) == Status::kOk);
  // A robot at the origin heading +x: pole 0 at range 3 ahead, 2 cm long (d2 = 1 in range
  // alone, with the pole's variance added); a stray reflector at (1, -2): no pole near it.
  Scan s;
  s.count = 2;
  s.obs[0] = Observation{3.02f, 0.0f, -1};
  s.obs[1] = Observation{std::hypot(1.0f, 2.0f), std::atan2(-2.0f, 1.0f), -1};
  ScanContext sc;
  REQUIRE(make_scan_context(s, c.sensor, 1, &sc) == 0);
  LocScan ls;
  loc_scan_from_context(sc, c.sensor.sigma_range_m, c.sensor.sigma_range_rel,
                        c.sensor.sigma_bearing_rad, &ls);
  const UpdateParams u = make_update_params(c);
  LocWeighParams w{};
  w.outlier_ll = -3.0f;
  w.gate_d2 = 6.0f;
  int32_t matched = -1;
  const float ll = loc_scan_log_likelihood(Pose2{}, ls, f.map_view(), u, w, &matched);
  const double d2 = 0.02 * 0.02 / (0.02 * 0.02 + 1e-4);
  CHECK(matched == 1);
  CHECK(ll == doctest::Approx(-0.5 * d2 - 3.0).epsilon(1e-4));
}

TEST_CASE(
    "localizer: a lost global start relocalises (kidnapped robot), a tracking start does not") {
  const auto map = grid_map(6, 4.0, 3, 2.5);
  Drive a;
  a.cx = 10.0;
  a.cy = 10.0;
  a.radius = 5.0;
  a.mount_x = a.mount_y = a.mount_yaw = 0.0;
  Drive b = a;
  b.cx = 8.0;
  b.cy = 12.0;
  b.radius = 3.0;
  const auto da = drive(a, map, 100, 1);
  const auto db = drive(b, map, 250, 2);
  for (bool global : {true, false}) {
    Step start{};
    start.x = a.cx;
    start.y = a.cy - a.radius;
    Localizer f;
    FilterConfig c = config_for(a, start, global ? 20000 : 2000);
    c.localisation.global_start = global;
    c.localisation.relocalise_after_scans = 10;
    REQUIRE(f.init(c) == Status::kOk);
    REQUIRE(f.set_map(map.data(), static_cast<int32_t>(map.size())) == Status::kOk);
    (void)run(&f, da);
    REQUIRE(f.state().converged);
    // Carried off to another circle: the scans stop fitting the cloud.
    (void)run(&f, db);
    INFO("global " << global << ": relocalisations " << f.localizer_stats().relocalisations
                   << ", final error " << pos_err(f.estimate(), db.back()));
    if (global) {
      CHECK(f.localizer_stats().relocalisations >= 1);
      CHECK(f.state().converged);
      CHECK(pos_err(f.estimate(), db.back()) < 0.10);
    } else {
      CHECK(f.localizer_stats().relocalisations == 0);
      CHECK_FALSE(f.state().converged);
    }
  }
}
