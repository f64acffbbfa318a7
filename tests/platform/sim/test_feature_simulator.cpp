// The feature simulator: determinism, the observation model (frame, noise, misses, occlusion,
// clutter, limits), the wheels and the controller, its world-file section.
#include <doctest/doctest.h>

#include <cmath>
#include <string>
#include <vector>

#include "sim/feature_simulator.hpp"

using namespace poleslam;
using namespace poleslam::sim;

namespace {

constexpr double kPi = 3.14159265358979323846;

/// Relative comparison: doctest's Approx adds 1 to the scale by default, which makes epsilon an
/// absolute tolerance for values much smaller than 1.
doctest::Approx rel(double value, double epsilon) {
  return doctest::Approx(value).epsilon(epsilon).scale(0.0);
}

/// Straight 20 m drive along +x, a scan every tick, a noise-free sensor and no slip.
WorldConfig straight_world() {
  WorldConfig w;
  w.name = "straight";
  w.path = {{0.0, 0.0}, {20.0, 0.0}};
  w.closed = false;
  w.laps = 1;
  w.robot.slip_sigma_rel = 0.0;
  w.lidar.scan_period_s = w.robot.control_period_s;
  w.lidar.mount_x_m = 0.0;
  w.features.sigma_range_m = 0.0;
  w.features.sigma_bearing_rad = 0.0;
  return w;
}

/// A ring of poles round the straight path, so many are in view at every scan.
void add_pole_rows(WorldConfig* w) {
  int32_t id = 1;
  for (double x = 1.0; x < 21.0; x += 2.0) {
    w->poles.push_back(Pole{id++, {x, 2.0}, 0.025});
    w->poles.push_back(Pole{id++, {x + 1.0, -2.5}, 0.025});
  }
}

const Pole& pole_by_id(const WorldConfig& w, int32_t id) {
  for (const Pole& p : w.poles) {
    if (p.id == id) return p;
  }
  return w.poles.front();
}

/// The pole's range and bearing from the scanner for the robot pose of tick t.
void true_scanner_polar(const WorldConfig& w, const SimTick& t, const Pole& p, double* range,
                        double* bearing) {
  const double c = std::cos(t.truth_theta_rad), s = std::sin(t.truth_theta_rad);
  const double sx = t.truth_x_m + c * w.lidar.mount_x_m - s * w.lidar.mount_y_m;
  const double sy = t.truth_y_m + s * w.lidar.mount_x_m + c * w.lidar.mount_y_m;
  *range = std::hypot(p.centre.x_m - sx, p.centre.y_m - sy);
  const double b =
      std::atan2(p.centre.y_m - sy, p.centre.x_m - sx) - t.truth_theta_rad - w.lidar.mount_yaw_rad;
  *bearing = std::atan2(std::sin(b), std::cos(b));
}

}  // namespace

TEST_CASE("feature simulator: the same seed gives the same run, another seed another") {
  WorldConfig w = straight_world();
  add_pole_rows(&w);
  w.robot.slip_sigma_rel = 0.01;
  w.features = FeatureSensorConfig{};
  w.features.miss_prob = 0.1;
  w.features.clutter_per_scan = 0.5;
  auto run = [&](uint64_t seed) {
    FeatureSimulator sim(w, seed);
    SimTick t;
    std::vector<double> trace;
    while (sim.next(&t)) {
      trace.push_back(t.truth_x_m);
      trace.push_back(t.left_increment_rad);
      for (const FeatureObservation& o : sim.observations()) {
        trace.push_back(o.range_m);
        trace.push_back(o.bearing_rad);
      }
    }
    return trace;
  };
  const std::vector<double> a = run(7), b = run(7), c = run(8);
  REQUIRE(a.size() > 10000);
  CHECK(a == b);
  CHECK(a != c);
}

TEST_CASE("feature simulator: noise-free observations are the poles seen from the scanner") {
  // GIVEN a scanner 0.49 m ahead, 0.1 m left and turned 0.2 rad on the robot
  WorldConfig w = straight_world();
  add_pole_rows(&w);
  w.lidar.mount_x_m = 0.49;
  w.lidar.mount_y_m = 0.1;
  w.lidar.mount_yaw_rad = 0.2;
  w.features.occlusion = false;
  FeatureSimulator sim(w, 1);
  SimTick t;
  int64_t checked = 0;
  while (sim.next(&t)) {
    for (const FeatureObservation& o : sim.observations()) {
      REQUIRE(o.pole_id > 0);
      double range = 0.0, bearing = 0.0;
      true_scanner_polar(w, t, pole_by_id(w, o.pole_id), &range, &bearing);
      // THEN every report is that pole's range and bearing in the scanner frame
      CHECK(std::fabs(o.range_m - range) < 1e-12);
      CHECK(std::fabs(o.bearing_rad - bearing) < 1e-12);
      // AND within the field and range
      CHECK(std::fabs(o.bearing_rad) <= 0.5 * w.lidar.fov_rad);
      CHECK(o.range_m <= w.lidar.max_range_m);
      ++checked;
    }
    // AND every pole in the field and range is reported (no misses configured)
    int32_t expected = 0;
    for (const Pole& p : w.poles) {
      double range = 0.0, bearing = 0.0;
      true_scanner_polar(w, t, p, &range, &bearing);
      if (range <= w.lidar.max_range_m && range >= w.features.min_range_m &&
          std::fabs(bearing) <= 0.5 * w.lidar.fov_rad)
        ++expected;
    }
    CHECK(static_cast<int32_t>(sim.observations().size()) == expected);
  }
  CHECK(checked > 5000);
  CHECK(sim.stats().missed == 0);
  CHECK(sim.stats().detected == sim.stats().poles_in_view);
}

TEST_CASE("feature simulator: range and bearing noise have the configured spread") {
  WorldConfig w = straight_world();
  add_pole_rows(&w);
  w.features.sigma_range_m = 0.015;
  w.features.sigma_bearing_rad = 0.005;
  w.features.occlusion = false;
  FeatureSimulator sim(w, 3);
  SimTick t;
  double sr = 0.0, sr2 = 0.0, sb = 0.0, sb2 = 0.0;
  int64_t n = 0;
  while (sim.next(&t)) {
    for (const FeatureObservation& o : sim.observations()) {
      double range = 0.0, bearing = 0.0;
      true_scanner_polar(w, t, pole_by_id(w, o.pole_id), &range, &bearing);
      const double er = o.range_m - range, eb = o.bearing_rad - bearing;
      sr += er;
      sr2 += er * er;
      sb += eb;
      sb2 += eb * eb;
      ++n;
    }
  }
  REQUIRE(n > 5000);
  const double dn = static_cast<double>(n);
  MESSAGE(n, " observations: range sd ", std::sqrt(sr2 / dn), ", bearing sd ", std::sqrt(sb2 / dn));
  CHECK(std::fabs(sr / dn) < 0.001);
  CHECK(std::fabs(sb / dn) < 0.0003);
  CHECK(std::sqrt(sr2 / dn) == rel(0.015, 0.05));
  CHECK(std::sqrt(sb2 / dn) == rel(0.005, 0.05));
}

TEST_CASE("feature simulator: misses at the configured rate, clutter as Poisson over the field") {
  WorldConfig w = straight_world();
  add_pole_rows(&w);
  w.features.miss_prob = 0.08;
  w.features.clutter_per_scan = 2.0;
  w.features.min_range_m = 0.5;
  FeatureSimulator sim(w, 11);
  SimTick t;
  std::vector<int64_t> per_scan;
  double bearing_sum = 0.0, range_sum = 0.0;
  while (sim.next(&t)) {
    int64_t clutter = 0;
    for (const FeatureObservation& o : sim.observations()) {
      if (o.pole_id >= 0) continue;
      ++clutter;
      CHECK(std::fabs(o.bearing_rad) <= 0.5 * w.lidar.fov_rad);
      CHECK(o.range_m >= 0.5);
      CHECK(o.range_m <= w.lidar.max_range_m);
      bearing_sum += o.bearing_rad;
      range_sum += o.range_m;
    }
    per_scan.push_back(clutter);
  }
  const FeatureStats& s = sim.stats();
  REQUIRE(s.scans == static_cast<int64_t>(per_scan.size()));
  REQUIRE(s.poles_in_view > 5000);
  const double visible = static_cast<double>(s.poles_in_view - s.occluded);
  const double miss_rate = static_cast<double>(s.missed) / visible;
  CHECK(miss_rate == rel(0.08, 0.12));
  CHECK(s.missed + s.detected + s.occluded == s.poles_in_view);
  // Poisson: mean and variance both equal the rate, and P(0) = exp(-rate).
  const double n = static_cast<double>(per_scan.size());
  double mean = 0.0, var = 0.0, zeros = 0.0;
  for (int64_t k : per_scan) {
    mean += static_cast<double>(k);
    zeros += k == 0 ? 1.0 : 0.0;
  }
  mean /= n;
  for (int64_t k : per_scan)
    var += (static_cast<double>(k) - mean) * (static_cast<double>(k) - mean);
  var /= n - 1.0;
  MESSAGE(n, " scans: clutter mean ", mean, ", variance ", var, ", P(0) ", zeros / n,
          "; miss rate ", miss_rate);
  CHECK(mean == rel(2.0, 0.04));
  CHECK(var == rel(2.0, 0.1));
  CHECK(zeros / n == rel(std::exp(-2.0), 0.15));
  CHECK(static_cast<double>(s.clutter) == mean * n);
  // Uniform over the field (mean bearing 0) and over the range interval (mean 4.25 m).
  CHECK(std::fabs(bearing_sum / static_cast<double>(s.clutter)) < 0.05);
  CHECK(range_sum / static_cast<double>(s.clutter) == rel(4.25, 0.03));
}

TEST_CASE("feature simulator: a nearer pole or a wall hides a pole; occlusion can be off") {
  // GIVEN the robot at the start of the path with two poles straight ahead, one behind the other
  WorldConfig w = straight_world();
  w.poles = {Pole{1, {3.0, 0.0}, 0.025}, Pole{2, {6.0, 0.01}, 0.025}, Pole{3, {4.0, 3.0}, 0.025}};
  w.walls = {Wall{{2.0, 1.0}, {2.0, 3.0}, false}};  // between the start and pole 3
  auto first_scan = [](const WorldConfig& world) {
    FeatureSimulator sim(world, 1);
    SimTick t;
    std::vector<int32_t> ids;
    if (sim.next(&t)) {
      for (const FeatureObservation& o : sim.observations()) ids.push_back(o.pole_id);
    }
    return ids;
  };
  // THEN only the nearer pole is seen
  CHECK(first_scan(w) == std::vector<int32_t>{1});
  w.features.occlusion = false;
  const std::vector<int32_t> all = first_scan(w);
  CHECK(all.size() == 3);
}

TEST_CASE("feature simulator: encoders see the wheels; true radius and slip move the ground") {
  auto drive = [](double radius_error, double slip) {
    WorldConfig w = straight_world();
    w.robot.wheel_radius_error_rel = radius_error;
    w.robot.slip_sigma_rel = slip;
    w.robot.encoder_counts_per_rev = 1e9;  // quantisation far below slip
    FeatureSimulator sim(w, 4);
    SimTick t;
    double odo = 0.0, sum = 0.0, sum2 = 0.0, px = 0.0;
    int64_t n = 0;
    while (sim.next(&t)) {
      const double enc = 0.5 * (t.left_increment_rad + t.right_increment_rad) * 0.1;
      odo += enc;
      if (enc > 0.005) {  // cruising: compare this tick's ground motion with the encoders
        const double ratio = (t.truth_x_m - px) / enc - 1.0;
        sum += ratio;
        sum2 += ratio * ratio;
        ++n;
      }
      px = t.truth_x_m;
    }
    const double mean = sum / static_cast<double>(n);
    return std::make_pair(t.truth_x_m / odo,
                          std::sqrt(sum2 / static_cast<double>(n) - mean * mean));
  };
  const auto exact = drive(0.0, 0.0);
  CHECK(exact.first == rel(1.0, 1e-6));
  CHECK(exact.second < 1e-6);
  CHECK(drive(0.02, 0.0).first == rel(1.02, 1e-6));
  // Independent slip per wheel: the mean of two has sd slip / sqrt(2).
  CHECK(drive(0.0, 0.02).second == rel(0.02 / std::sqrt(2.0), 0.1));
}

TEST_CASE("feature simulator: the controller drives the loop twice, close to the path") {
  WorldConfig w;
  w.name = "loop";
  w.path = {{4, 3}, {16, 3}, {17, 4}, {17, 8}, {16, 9}, {4, 9}, {3, 8}, {3, 4}};
  w.laps = 2;
  FeatureSimulator sim(w, 2);
  SimTick t;
  double max_off = 0.0, driven = 0.0, px = 4.0, py = 3.0;
  double quarter_turns = 0.0, last_th = 0.0;
  while (sim.next(&t)) {
    double off = 1e9;
    for (size_t i = 0; i < w.path.size(); ++i) {
      const Vec2 a = w.path[i], b = w.path[(i + 1) % w.path.size()];
      const double ex = b.x_m - a.x_m, ey = b.y_m - a.y_m;
      double f = ((t.truth_x_m - a.x_m) * ex + (t.truth_y_m - a.y_m) * ey) / (ex * ex + ey * ey);
      f = std::fmin(1.0, std::fmax(0.0, f));
      off = std::fmin(off, std::hypot(t.truth_x_m - a.x_m - f * ex, t.truth_y_m - a.y_m - f * ey));
    }
    max_off = std::fmax(max_off, off);
    driven += std::hypot(t.truth_x_m - px, t.truth_y_m - py);
    px = t.truth_x_m;
    py = t.truth_y_m;
    double d = t.truth_theta_rad - last_th;
    d = std::atan2(std::sin(d), std::cos(d));
    quarter_turns += d / (0.5 * kPi);
    last_th = t.truth_theta_rad;
  }
  MESSAGE("largest distance from the path ", max_off, " m, driven ", driven, " m");
  CHECK(max_off < 0.3);
  CHECK(driven == rel(sim.path_length_m(), 0.02));
  // Two counter-clockwise laps, ending on the last chamfer's heading (-45 degrees).
  CHECK(quarter_turns == rel(7.5, 0.01));
  CHECK(std::hypot(t.truth_x_m - 4.0, t.truth_y_m - 3.0) < 0.1);  // back at the start, stopped
  CHECK(std::fabs(t.v_mps) < 1e-3);
}

TEST_CASE("world files: the features section, its errors and limits") {
  WorldConfig w;
  std::string err;
  REQUIRE_MESSAGE(parse_world("path: [[0,0],[1,0]]\nfeatures:\n  sigma_range_m: 0.02\n"
                              "  sigma_bearing_rad: 0.004\n  miss_prob: 0.1\n"
                              "  clutter_per_scan: 0.5\n  min_range_m: 0.3\n  occlusion: false\n",
                              "t.yaml", &w, &err),
                  err);
  CHECK(w.features.sigma_range_m == 0.02);
  CHECK(w.features.sigma_bearing_rad == 0.004);
  CHECK(w.features.miss_prob == 0.1);
  CHECK(w.features.clutter_per_scan == 0.5);
  CHECK(w.features.min_range_m == 0.3);
  CHECK_FALSE(w.features.occlusion);

  CHECK_FALSE(
      parse_world("path: [[0,0],[1,0]]\nfeatures:\n  miss_probability: 0.1\n", "t.yaml", &w, &err));
  CHECK(err.find("t.yaml:3") != std::string::npos);
  CHECK(err.find("miss_probability") != std::string::npos);
  CHECK_FALSE(parse_world("path: [[0,0],[1,0]]\nfeatures: {miss_prob: 1.5}\n", "t.yaml", &w, &err));
  CHECK(err.find("features.miss_prob") != std::string::npos);
  CHECK_FALSE(
      parse_world("path: [[0,0],[1,0]]\nfeatures: {clutter_per_scan: -1}\n", "t.yaml", &w, &err));
  CHECK(err.find("features.clutter_per_scan") != std::string::npos);
  CHECK_FALSE(parse_world("path: [[0,0],[1,0]]\nfeatures: {min_range_m: 9}\n", "t.yaml", &w, &err));
  CHECK(err.find("features.min_range_m") != std::string::npos);

  // An invalid world never runs.
  WorldConfig bad = straight_world();
  bad.features.sigma_range_m = -1.0;
  FeatureSimulator sim(bad, 1);
  SimTick t;
  CHECK_FALSE(sim.next(&t));
}
