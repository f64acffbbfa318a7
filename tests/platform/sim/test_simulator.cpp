// Simulator: determinism, exact ray casting, occlusion, encoders, the default world's promises.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "sim/feature_simulator.hpp"
#include "sim/simulator.hpp"
#include "units/angle.hpp"

using namespace poleslam;
using namespace poleslam::sim;

namespace {

using poleslam::units::kPi;

/// A straight corridor world without noise: the robot drives +x from the origin.
WorldConfig quiet_world() {
  WorldConfig w;
  w.name = "quiet";
  w.path = {{0.0, 0.0}, {20.0, 0.0}};
  w.closed = false;
  w.laps = 1;
  w.robot.slip_sigma_rel = 0.0;
  w.lidar.range_sigma_m = 0.0;
  w.lidar.resolution_m = 0.0;
  w.lidar.false_reflective_prob = 0.0;
  w.lidar.scan_period_s = w.robot.control_period_s;  // a scan every tick
  return w;
}

}  // namespace

TEST_CASE("ray_segment and ray_circle are exact on constructed geometry") {
  CHECK(ray_segment({0, 0}, 0.0, {5, -1}, {5, 1}) == doctest::Approx(5.0).epsilon(1e-14));
  // 45 degrees onto the vertical segment x = 3: distance 3 * sqrt(2).
  CHECK(ray_segment({0, 0}, kPi / 4, {3, -5}, {3, 5}) == doctest::Approx(3.0 * std::sqrt(2.0)));
  CHECK(ray_segment({0, 0}, kPi, {5, -1}, {5, 1}) < 0.0);  // behind
  CHECK(ray_segment({0, 0}, 0.5, {5, -1}, {5, 1}) < 0.0);  // passes above the end
  CHECK(ray_segment({0, 0}, 0.0, {1, 0}, {4, 0}) < 0.0);   // collinear: grazing, no surface
  CHECK(ray_circle({0, 0}, 0.0, {3, 0}, 0.5) == doctest::Approx(2.5).epsilon(1e-14));
  // Off-centre hit: y offset 0.3 on r = 0.5 -> x = 3 - 0.4.
  CHECK(ray_circle({0, 0}, 0.0, {3, 0.3}, 0.5) == doctest::Approx(2.6).epsilon(1e-14));
  CHECK(ray_circle({0, 0}, 0.0, {3, 0.6}, 0.5) < 0.0);                  // miss
  CHECK(ray_circle({3, 0}, 0.0, {3, 0}, 0.5) == doctest::Approx(0.5));  // from inside: exit
  CHECK(ray_circle({0, 0}, kPi, {3, 0}, 0.5) < 0.0);                    // behind
}

TEST_CASE("default world: parses from the embedded copy and equals the shipped file") {
  const WorldConfig w = default_world();
  REQUIRE(w.poles.size() == 16);
  CHECK(w.name == "lab_hall");
  CHECK(w.laps == 2);
  CHECK(w.lidar.beam_count() == 361);
  WorldConfig f;
  std::string err;
  REQUIRE_MESSAGE(load_world(std::string(POLESLAM_SIM_WORLDS_DIR) + "/lab_hall.yaml", &f, &err),
                  err);
  REQUIRE(f.poles.size() == w.poles.size());
  for (size_t i = 0; i < w.poles.size(); ++i) {
    CHECK(f.poles[i].id == w.poles[i].id);
    CHECK(f.poles[i].centre.x_m == w.poles[i].centre.x_m);
    CHECK(f.poles[i].centre.y_m == w.poles[i].centre.y_m);
  }
  CHECK(f.path.size() == w.path.size());
  CHECK(f.walls.size() == w.walls.size());
  CHECK(f.walkers.size() == w.walkers.size());
}

TEST_CASE("shipped worlds: poles at least 1.5 m apart, 5 cm diameter, ids unique") {
  for (std::string file : {"lab_hall.yaml", "lab_hall_asym.yaml", "warehouse.yaml"}) {
    CAPTURE(file);
    WorldConfig w;
    std::string err;
    REQUIRE_MESSAGE(load_world(POLESLAM_SIM_WORLDS_DIR "/" + file, &w, &err), err);
    for (size_t i = 0; i < w.poles.size(); ++i) {
      CHECK(w.poles[i].radius_m == doctest::Approx(0.025));
      for (size_t j = i + 1; j < w.poles.size(); ++j) {
        const double d = std::hypot(w.poles[i].centre.x_m - w.poles[j].centre.x_m,
                                    w.poles[i].centre.y_m - w.poles[j].centre.y_m);
        CHECK_MESSAGE(d >= 1.5, "poles ", w.poles[i].id, " and ", w.poles[j].id);
        CHECK(w.poles[i].id != w.poles[j].id);
      }
    }
  }
  WorldConfig big;
  std::string err;
  REQUIRE(load_world(std::string(POLESLAM_SIM_WORLDS_DIR) + "/warehouse.yaml", &big, &err));
  CHECK(big.poles.size() >= 40);
  CHECK(big.walkers.size() > default_world().walkers.size());
}

TEST_CASE("shipped worlds: at least 3 poles within range and field at every tick of the path") {
  for (std::string file : {"lab_hall.yaml", "lab_hall_asym.yaml", "warehouse.yaml"}) {
    CAPTURE(file);
    WorldConfig w;
    std::string err;
    REQUIRE(load_world(POLESLAM_SIM_WORLDS_DIR "/" + file, &w, &err));
    Simulator sim(w, 1);
    SimTick t;
    int min_visible = 1000;
    uint64_t n = 0;
    while (sim.next(&t)) {
      const int v = count_visible_poles(w, t.truth_x_m, t.truth_y_m, t.truth_theta_rad);
      if (v < min_visible) min_visible = v;
      ++n;
    }
    CHECK(n > 1000);
    CHECK(min_visible >= 3);
  }
}

TEST_CASE("the default world maps onto itself by a half turn; lab_hall_asym does not") {
  // Poles of `w` with a pole within 0.3 m after a half turn about the hall's centre (10, 6).
  const auto symmetric_poles = [](const WorldConfig& w) {
    int n = 0;
    for (const auto& p : w.poles) {
      const double x = 20.0 - p.centre.x_m, y = 12.0 - p.centre.y_m;
      bool twin = false;
      for (const auto& q : w.poles)
        twin = twin || std::hypot(q.centre.x_m - x, q.centre.y_m - y) < 0.3;
      n += twin ? 1 : 0;
    }
    return n;
  };
  const WorldConfig d = default_world();
  CHECK(symmetric_poles(d) == static_cast<int>(d.poles.size()));
  WorldConfig a;
  std::string err;
  REQUIRE_MESSAGE(
      load_world(std::string(POLESLAM_SIM_WORLDS_DIR) + "/lab_hall_asym.yaml", &a, &err), err);
  REQUIRE(a.poles.size() == d.poles.size());
  // Only poles 2 and 16 moved (and with them their twins lost their match).
  int moved = 0;
  for (size_t i = 0; i < a.poles.size(); ++i) {
    if (a.poles[i].centre.x_m != d.poles[i].centre.x_m ||
        a.poles[i].centre.y_m != d.poles[i].centre.y_m) {
      ++moved;
      CHECK((a.poles[i].id == 2 || a.poles[i].id == 16));
    }
  }
  CHECK(moved == 2);
  CHECK(symmetric_poles(a) <= static_cast<int>(a.poles.size()) - 2);
  CHECK(a.path.size() == d.path.size());
  CHECK(a.walls.size() == d.walls.size());
}

TEST_CASE("default world: the robot drives the loop twice and comes back to the start") {
  const WorldConfig w = default_world();
  Simulator sim(w, 7);
  SimTick t;
  double driven = 0.0, px = w.path[0].x_m, py = w.path[0].y_m;
  uint64_t scans = 0;
  double max_v = 0.0, max_w = 0.0;
  // Count how often the robot passes close to each waypoint (twice per lap expected >= laps).
  std::vector<int> passes(w.path.size(), 0);
  std::vector<bool> near(w.path.size(), false);
  while (sim.next(&t)) {
    driven += std::hypot(t.truth_x_m - px, t.truth_y_m - py);
    px = t.truth_x_m;
    py = t.truth_y_m;
    if (t.has_scan) ++scans;
    max_v = std::max(max_v, std::fabs(t.v_mps));
    max_w = std::max(max_w, std::fabs(t.omega_radps));
    for (size_t i = 0; i < w.path.size(); ++i) {
      const bool is_near =
          std::hypot(t.truth_x_m - w.path[i].x_m, t.truth_y_m - w.path[i].y_m) < 0.5;
      if (is_near && !near[i]) ++passes[i];
      near[i] = is_near;
    }
  }
  CHECK(std::hypot(px - w.path[0].x_m, py - w.path[0].y_m) < 0.1);
  CHECK(driven == doctest::Approx(sim.path_length_m()).epsilon(0.05));
  for (size_t i = 1; i < passes.size(); ++i) CHECK(passes[i] == w.laps);
  CHECK(max_v <= w.robot.max_speed_mps + 1e-9);
  CHECK(max_w <= w.robot.max_yaw_rate_radps + 1e-9);
  const double seconds = static_cast<double>(t.stamp_us) * 1e-6;
  CHECK(static_cast<double>(scans) ==
        doctest::Approx(seconds / w.lidar.scan_period_s).epsilon(0.01));
}

TEST_CASE("determinism: the same seed gives the same ticks and scans, bit for bit") {
  const WorldConfig w = default_world();
  Simulator a(w, 42), b(w, 42), c(w, 43);
  SimTick ta, tb, tc;
  bool any_difference_c = false;
  for (int i = 0; i < 600; ++i) {
    REQUIRE(a.next(&ta));
    REQUIRE(b.next(&tb));
    REQUIRE(c.next(&tc));
    REQUIRE(std::memcmp(&ta.truth_x_m, &tb.truth_x_m, sizeof(double)) == 0);
    REQUIRE(ta.truth_theta_rad == tb.truth_theta_rad);
    REQUIRE(ta.left_wheel_angle_rad == tb.left_wheel_angle_rad);
    REQUIRE(ta.right_increment_rad == tb.right_increment_rad);
    REQUIRE(ta.has_scan == tb.has_scan);
    if (ta.has_scan) {
      const hal::ScanFrame& sa = a.scan();
      const hal::ScanFrame& sb = b.scan();
      REQUIRE(sa.beam_count == sb.beam_count);
      REQUIRE(std::memcmp(sa.range_m, sb.range_m, sa.beam_count * sizeof(float)) == 0);
      REQUIRE(std::memcmp(sa.flags, sb.flags, sa.beam_count) == 0);
      if (std::memcmp(sa.range_m, c.scan().range_m, sa.beam_count * sizeof(float)) != 0)
        any_difference_c = true;
    }
    if (ta.truth_x_m != tc.truth_x_m) any_difference_c = true;
  }
  CHECK(any_difference_c);  // the seed matters
}

TEST_CASE("scan: ranges against a wall equal the exact ray length (no noise)") {
  WorldConfig w = quiet_world();
  w.walls = {{{5.0, -20.0}, {5.0, 20.0}, false}};
  Simulator sim(w, 1);
  SimTick t;
  REQUIRE(sim.next(&t));
  REQUIRE(t.has_scan);
  const hal::ScanFrame& s = sim.scan();
  REQUIRE(s.beam_count == 361);
  CHECK(s.start_angle_rad == doctest::Approx(-kPi / 2));
  const double sx = t.truth_x_m + std::cos(t.truth_theta_rad) * w.lidar.mount_x_m;
  const double sy = t.truth_y_m + std::sin(t.truth_theta_rad) * w.lidar.mount_x_m;
  int checked = 0;
  for (int i = 0; i < s.beam_count; ++i) {
    const double a = t.truth_theta_rad + s.start_angle_rad + i * static_cast<double>(s.step_rad);
    const double c = std::cos(a);
    if (c <= 1e-9) continue;
    const double expect = (5.0 - sx) / c;
    // The wall is 20 m long: beams at steep angles leave through its ends.
    const double y_hit = sy + expect * std::sin(a);
    if (expect > w.lidar.max_range_m || std::fabs(y_hit) > 20.0) {
      CHECK((s.flags[i] & hal::kBeamOverRange) != 0);
      continue;
    }
    REQUIRE((s.flags[i] & hal::kBeamValid) != 0);
    CHECK((s.flags[i] & hal::kBeamReflective) == 0);
    CHECK(s.range_m[i] == doctest::Approx(expect).epsilon(1e-6));
    ++checked;
  }
  CHECK(checked > 200);
}

TEST_CASE("scan: a pole is reflective and a walker in front of it occludes it") {
  WorldConfig w = quiet_world();
  w.poles = {Pole{1, {4.0, 0.0}, 0.025}};
  Simulator clear(w, 1);
  SimTick t;
  REQUIRE(clear.next(&t));
  const hal::ScanFrame& s = clear.scan();
  const int centre = 180;  // beam straight ahead
  REQUIRE((s.flags[centre] & hal::kBeamReflective) != 0);
  const double sx = t.truth_x_m + w.lidar.mount_x_m;
  CHECK(s.range_m[centre] == doctest::Approx(4.0 - 0.025 - sx).epsilon(1e-5));
  int reflective = 0;
  for (int i = 0; i < s.beam_count; ++i) reflective += (s.flags[i] & hal::kBeamReflective) ? 1 : 0;
  CHECK(reflective >= 1);
  CHECK(reflective <= 3);

  w.walkers = {Walker{{2.0, 0.0}, {2.0, 0.0}, 0.0, 0.25, 0.0}};  // standing still
  Simulator blocked(w, 1);
  REQUIRE(blocked.next(&t));
  const hal::ScanFrame& b = blocked.scan();
  for (int i = 0; i < b.beam_count; ++i) CHECK((b.flags[i] & hal::kBeamReflective) == 0);
  CHECK(b.range_m[centre] == doctest::Approx(2.0 - 0.25 - sx).epsilon(1e-5));
}

TEST_CASE("scan: a walking person passes and uncovers the pole again") {
  WorldConfig w = quiet_world();
  w.path = {{0.0, 0.0}, {0.5, 0.0}};
  w.robot.max_speed_mps = 0.01;  // nearly standing
  w.poles = {Pole{1, {4.0, 0.0}, 0.025}};
  w.walkers = {Walker{{2.0, -3.0}, {2.0, 3.0}, 1.0, 0.25, 0.0}};  // crosses the line of sight
  Simulator sim(w, 1);
  SimTick t;
  int seen = 0, hidden = 0;
  for (int k = 0; k < 400 && sim.next(&t); ++k) {
    bool pole = false;
    for (int i = 170; i <= 190; ++i) pole |= (sim.scan().flags[i] & hal::kBeamReflective) != 0;
    (pole ? seen : hidden)++;
  }
  CHECK(seen > 0);
  CHECK(hidden > 0);
  // The walker covers the line of sight for about 2 * 0.25 m / 1 m/s out of every 12 s.
  CHECK(hidden < seen);
}

TEST_CASE("encoders: readings are whole counts; increments sum to the cumulative angle") {
  WorldConfig w = quiet_world();
  w.robot.encoder_counts_per_rev = 64;
  Simulator sim(w, 3);
  SimTick t;
  const double q = 2 * kPi / 64;
  double sum_l = 0.0, sum_r = 0.0;
  while (sim.next(&t)) {
    const double kl = t.left_wheel_angle_rad / q;
    CHECK(std::fabs(kl - std::round(kl)) < 1e-9);
    const double ki = t.right_increment_rad / q;
    CHECK(std::fabs(ki - std::round(ki)) < 1e-9);
    sum_l += t.left_increment_rad;
    sum_r += t.right_increment_rad;
  }
  CHECK(sum_l == doctest::Approx(t.left_wheel_angle_rad));
  CHECK(sum_r == doctest::Approx(t.right_wheel_angle_rad));
  // 20 m straight on r = 0.1 m wheels: the mean wheel angle is the distance, within one count.
  CHECK(t.truth_x_m == doctest::Approx(20.0).epsilon(0.002));
  const double mean_angle = 0.5 * (t.left_wheel_angle_rad + t.right_wheel_angle_rad);
  CHECK(std::fabs(mean_angle - t.truth_x_m / 0.1) <= q + 1e-6);
}

TEST_CASE("encoders: dead reckoning matches truth without slip; radius error shows up") {
  auto dead_reckon_error = [](double radius_error, double slip) {
    WorldConfig w = default_world();
    w.laps = 1;
    w.robot.slip_sigma_rel = slip;
    w.robot.wheel_radius_error_rel = radius_error;
    Simulator sim(w, 5);
    SimTick t;
    double x = w.path[0].x_m, y = w.path[0].y_m, th = w.start_theta_rad;
    double dist_odo = 0.0, dist_true = 0.0, px = x, py = y;
    double max_err = 0.0;
    while (sim.next(&t)) {
      const double dl = t.left_increment_rad * w.robot.wheel_radius_m;
      const double dr = t.right_increment_rad * w.robot.wheel_radius_m;
      const double ds = 0.5 * (dl + dr), dth = (dr - dl) / w.robot.track_width_m;
      x += ds * std::cos(th + 0.5 * dth);
      y += ds * std::sin(th + 0.5 * dth);
      th += dth;
      dist_odo += ds;
      dist_true += std::hypot(t.truth_x_m - px, t.truth_y_m - py);
      px = t.truth_x_m;
      py = t.truth_y_m;
      max_err = std::max(max_err, std::hypot(x - t.truth_x_m, y - t.truth_y_m));
    }
    return std::make_pair(max_err, dist_true / dist_odo);
  };
  const auto exact = dead_reckon_error(0.0, 0.0);
  CHECK(exact.first < 0.05);  // quantisation only, 4096 counts per rev
  CHECK(exact.second == doctest::Approx(1.0).epsilon(1e-3));
  const auto scaled = dead_reckon_error(0.02, 0.0);
  CHECK(scaled.second == doctest::Approx(1.02).epsilon(1e-3));
  const auto slipping = dead_reckon_error(0.0, 0.02);
  CHECK(slipping.first > exact.first);
}

TEST_CASE("scan: false reflective returns appear at the configured rate, only on surfaces") {
  WorldConfig w = quiet_world();
  w.walls = {{{5.0, -20.0}, {5.0, 20.0}, false}};
  w.lidar.false_reflective_prob = 0.05;
  Simulator sim(w, 11);
  SimTick t;
  long valid = 0, refl = 0;
  for (int k = 0; k < 100 && sim.next(&t); ++k) {
    const hal::ScanFrame& s = sim.scan();
    for (int i = 0; i < s.beam_count; ++i) {
      if (s.flags[i] & hal::kBeamValid) ++valid;
      if (s.flags[i] & hal::kBeamReflective) {
        ++refl;
        CHECK((s.flags[i] & hal::kBeamValid) != 0);
      }
    }
  }
  REQUIRE(valid > 10000);
  const double rate = static_cast<double>(refl) / static_cast<double>(valid);
  CHECK(rate == doctest::Approx(0.05).epsilon(0.15));
}

TEST_CASE("scan: a reflective wall strip flags every beam on it") {
  WorldConfig w = quiet_world();
  w.walls = {{{5.0, -0.5}, {5.0, 0.5}, true}};
  Simulator sim(w, 1);
  SimTick t;
  REQUIRE(sim.next(&t));
  int refl = 0;
  for (int i = 0; i < sim.scan().beam_count; ++i)
    refl += (sim.scan().flags[i] & hal::kBeamReflective) ? 1 : 0;
  CHECK(refl >= 20);  // 1 m at ~4.8 m: about 12 degrees
}

TEST_CASE("scan: range noise and resolution") {
  WorldConfig w = quiet_world();
  w.walls = {{{5.0, -20.0}, {5.0, 20.0}, false}};
  w.lidar.range_sigma_m = 0.01;
  w.lidar.resolution_m = 0.01;
  Simulator sim(w, 9);
  SimTick t;
  double sum2 = 0.0;
  long n = 0;
  for (int k = 0; k < 20 && sim.next(&t); ++k) {
    const hal::ScanFrame& s = sim.scan();
    const double sx = t.truth_x_m + w.lidar.mount_x_m;
    for (int i = 150; i <= 210; ++i) {
      const double a = t.truth_theta_rad + s.start_angle_rad + i * static_cast<double>(s.step_rad);
      const double r = s.range_m[i];
      CHECK(std::fabs(r * 100.0 - std::round(r * 100.0)) < 1e-3);  // whole centimetres
      const double e = r - (5.0 - sx) / std::cos(a);
      sum2 += e * e;
      ++n;
    }
  }
  const double rms = std::sqrt(sum2 / n);
  // sigma 1 cm plus uniform rounding (0.29 cm): about 1.04 cm.
  CHECK(rms > 0.008);
  CHECK(rms < 0.013);
}

TEST_CASE("world files: errors name the file, the line and the field") {
  WorldConfig w;
  std::string err;
  CHECK_FALSE(load_world("/nonexistent/world.yaml", &w, &err));
  CHECK(err.find("/nonexistent/world.yaml") != std::string::npos);

  CHECK_FALSE(parse_world("name: x\npath:\n  - [0, 0]\n  - [1, zz]\n", "t.yaml", &w, &err));
  CHECK(err.find("t.yaml:4") != std::string::npos);
  CHECK(err.find("path[1]") != std::string::npos);

  CHECK_FALSE(parse_world("name: x\nrobot:\n  wheel_radiuss_m: 0.1\npath: [[0,0],[1,0]]\n",
                          "t.yaml", &w, &err));
  CHECK(err.find("t.yaml:3") != std::string::npos);
  CHECK(err.find("wheel_radiuss_m") != std::string::npos);

  CHECK_FALSE(parse_world("path: [[0,0],[1,0]]\nposes: []\n", "t.yaml", &w, &err));
  CHECK(err.find("poses") != std::string::npos);

  CHECK_FALSE(parse_world("path: [[0,0]]\n", "t.yaml", &w, &err));
  CHECK(err.find("path") != std::string::npos);

  CHECK_FALSE(
      parse_world("path: [[0,0],[1,0]]\npoles: [{id: 1, x: 0, y: 1}, {id: 1, x: 3, y: 1}]\n",
                  "t.yaml", &w, &err));
  CHECK(err.find("duplicate") != std::string::npos);

  CHECK_FALSE(parse_world("path: [[0,0],[1,0]]\nlidar: {step_deg: 0.01}\n", "t.yaml", &w, &err));
  CHECK(err.find("beams") != std::string::npos);

  CHECK_FALSE(parse_world("path: [[0,0],[1,0]]\nlaps: .nan\n", "t.yaml", &w, &err));
  CHECK_FALSE(parse_world("path: [[0,0],[1,0]\n", "t.yaml", &w, &err));  // YAML syntax
  CHECK(err.find("t.yaml:") != std::string::npos);

  CHECK(parse_world(
      "path: [[0,0],[1,0]]\nwalls: [[0,1,5,1], {a: [0,2], b: [5,2], reflective: true}]\n", "t.yaml",
      &w, &err));
  REQUIRE(w.walls.size() == 2);
  CHECK(w.walls[1].reflective);
}

TEST_CASE("an invalid world never runs") {
  WorldConfig w = quiet_world();
  w.path.resize(1);
  Simulator sim(w, 1);
  SimTick t;
  CHECK_FALSE(sim.next(&t));
  std::string err;
  CHECK_FALSE(validate_world(w, &err));
  CHECK(!err.empty());
}

namespace {

/// Runs `Sim` over `w` and returns every tick.
template <typename Sim>
std::vector<SimTick> all_ticks(const WorldConfig& w, uint64_t seed) {
  Sim sim(w, seed);
  std::vector<SimTick> out;
  SimTick t;
  while (sim.next(&t)) out.push_back(t);
  return out;
}

/// The gyro's promises, for either simulator: off by default; exact (the true turn over the tick,
/// slip included) without noise; the same slip and sensor draws as the world without a gyro; its
/// bias, scale error and noise as configured.
template <typename Sim>
void check_gyro() {
  WorldConfig w = default_world();
  w.laps = 1;
  const std::vector<SimTick> plain = all_ticks<Sim>(w, 7);
  REQUIRE(plain.size() > 1000);
  for (const SimTick& t : plain) REQUIRE_FALSE(t.has_gyro);

  w.gyro.enabled = true;
  w.gyro.rate_sigma_radps = 0.0;
  const std::vector<SimTick> exact = all_ticks<Sim>(w, 7);
  REQUIRE(exact.size() == plain.size());
  const double dt = w.robot.control_period_s;
  double worst = 0.0;
  for (size_t i = 1; i < exact.size(); ++i) {
    const SimTick& t = exact[i];
    REQUIRE(t.has_gyro);
    // Everything else is drawn as without the gyro.
    REQUIRE(t.truth_x_m == plain[i].truth_x_m);
    REQUIRE(t.left_increment_rad == plain[i].left_increment_rad);
    CHECK(t.gyro_stamp_us == exact[i - 1].stamp_us);
    const double turn = units::wrap_angle(t.truth_theta_rad - exact[i - 1].truth_theta_rad);
    worst = std::max(worst, std::fabs(t.gyro_radps * dt - turn));
  }
  CHECK(worst < 1e-12);

  // Bias, scale and noise: the residual against the true rate has the bias as its mean and the
  // noise as its spread; the scale error shows in the regression on the true rate.
  w.gyro.rate_sigma_radps = 0.01;
  w.gyro.bias_radps = 0.003;
  w.gyro.scale_error_rel = 0.05;
  const std::vector<SimTick> noisy = all_ticks<Sim>(w, 7);
  double n = 0, sr = 0, srr = 0, sx = 0, sxx = 0, sxr = 0;
  for (size_t i = 1; i < noisy.size(); ++i) {
    const double rate = exact[i].gyro_radps;  // the true rate
    const double res = noisy[i].gyro_radps - rate;
    n += 1;
    sr += res;
    srr += res * res;
    sx += rate;
    sxx += rate * rate;
    sxr += rate * res;
  }
  const double slope = (n * sxr - sx * sr) / (n * sxx - sx * sx);
  const double mean = (sr - slope * sx) / n;
  const double var = srr / n - (sr / n) * (sr / n);
  CHECK(slope == doctest::Approx(0.05).epsilon(0.2));
  CHECK(mean == doctest::Approx(0.003).epsilon(0.2));
  CHECK(std::sqrt(var) == doctest::Approx(0.01).epsilon(0.1));
  // A random walk moves the bias: late readings drift away from early ones (same draws of the
  // white noise, so the difference is the walk alone).
  w.gyro.bias_walk_radps_per_sqrt_s = 0.001;
  const std::vector<SimTick> walking = all_ticks<Sim>(w, 7);
  const double late = walking.back().gyro_radps - noisy.back().gyro_radps;
  CHECK(std::fabs(late) > 1e-4);
  CHECK(std::fabs(walking[1].gyro_radps - noisy[1].gyro_radps) < 1e-3);  // one step of it
}

}  // namespace

TEST_CASE("gyro: both simulators read the true turn through the configured errors") {
  SUBCASE("beam simulator") {
    check_gyro<Simulator>();
  }
  SUBCASE("feature simulator") {
    check_gyro<FeatureSimulator>();
  }
}

TEST_CASE("world files: the gyro section, its errors and limits") {
  WorldConfig w;
  std::string err;
  REQUIRE(
      parse_world("path: [[0,0],[1,0]]\ngyro: {rate_sigma_radps: 0.001, bias_radps: -0.002, "
                  "bias_walk_radps_per_sqrt_s: 1e-5, scale_error_rel: 0.01}\n",
                  "t.yaml", &w, &err));
  CHECK(w.gyro.enabled);
  CHECK(w.gyro.rate_sigma_radps == 0.001);
  CHECK(w.gyro.bias_radps == -0.002);
  CHECK(w.gyro.bias_walk_radps_per_sqrt_s == 1e-5);
  CHECK(w.gyro.scale_error_rel == 0.01);
  REQUIRE(parse_world("path: [[0,0],[1,0]]\ngyro: {enabled: false}\n", "t.yaml", &w, &err));
  CHECK_FALSE(w.gyro.enabled);
  WorldConfig none;
  REQUIRE(parse_world("path: [[0,0],[1,0]]\n", "t.yaml", &none, &err));
  CHECK_FALSE(none.gyro.enabled);
  CHECK_FALSE(parse_world("path: [[0,0],[1,0]]\ngyro: {rate_sigma: 0.1}\n", "t.yaml", &w, &err));
  CHECK(err.find("rate_sigma") != std::string::npos);
  CHECK_FALSE(parse_world("path: [[0,0],[1,0]]\ngyro: 3\n", "t.yaml", &w, &err));
  for (const char* bad : {"rate_sigma_radps: -1", "rate_sigma_radps: .nan", "bias_radps: 2",
                          "bias_walk_radps_per_sqrt_s: -0.1", "scale_error_rel: 0.5"}) {
    CAPTURE(bad);
    const bool ok =
        parse_world(std::string("path: [[0,0],[1,0]]\ngyro: {") + bad + "}\n", "t.yaml", &w, &err);
    CHECK_FALSE((ok && validate_world(w, &err)));
    CHECK(err.find("gyro.") != std::string::npos);
  }
}
