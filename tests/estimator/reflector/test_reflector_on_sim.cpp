// The simulator's raw scans through reflector extraction: poles come out at their true
// robot-frame positions.
#include <doctest/doctest.h>

#include <cmath>
#include <string>
#include <vector>

#include "estimator/reflector_extraction.hpp"
#include "platform/sim/sim_scan_view.hpp"
#include "sim/simulator.hpp"

using namespace poleslam;

namespace {

struct Result {
  long matched = 0, near_matched = 0, unmatched = 0, visible = 0, scans = 0;
  double max_near_error = 0.0, sum2 = 0.0;
};

/// Runs the world, extracts every scan, matches each observation to the nearest true pole in
/// the scanner frame (computed from the truth pose and the mount here).
Result run(const sim::WorldConfig& w, uint64_t seed, long max_ticks, double near_m,
           estimator::ReflectorConfig cfg = {}) {
  sim::Simulator s(w, seed);
  cfg.max_range_m = static_cast<float>(w.lidar.max_range_m);
  test::SimScanView masks;
  sim::SimTick t;
  Result r;
  for (long k = 0; k < max_ticks && s.next(&t); ++k) {
    if (!t.has_scan) continue;
    ++r.scans;
    estimator::Scan out;
    REQUIRE(estimator::extract_reflectors(masks.view_of(s.scan()), cfg, &out, nullptr) !=
            estimator::Status::kInvalidArgument);
    r.visible += sim::count_visible_poles(w, t.truth_x_m, t.truth_y_m, t.truth_theta_rad);
    // The scanner's pose in the world.
    const double th = t.truth_theta_rad;
    const double sx =
        t.truth_x_m + std::cos(th) * w.lidar.mount_x_m - std::sin(th) * w.lidar.mount_y_m;
    const double sy =
        t.truth_y_m + std::sin(th) * w.lidar.mount_x_m + std::cos(th) * w.lidar.mount_y_m;
    const double c = std::cos(th + w.lidar.mount_yaw_rad),
                 sn = std::sin(th + w.lidar.mount_yaw_rad);
    for (int j = 0; j < out.count; ++j) {
      const double ox = out.obs[j].range_m * std::cos(out.obs[j].bearing_rad);
      const double oy = out.obs[j].range_m * std::sin(out.obs[j].bearing_rad);
      double best = 1e9, best_range = 0.0;
      for (const sim::Pole& p : w.poles) {
        const double dx = p.centre.x_m - sx, dy = p.centre.y_m - sy;
        const double px = c * dx + sn * dy, py = -sn * dx + c * dy;  // scanner frame
        const double e = std::hypot(ox - px, oy - py);
        if (e < best) {
          best = e;
          best_range = std::hypot(px, py);
        }
      }
      if (best > 0.3) {
        ++r.unmatched;
        continue;
      }
      ++r.matched;
      r.sum2 += best * best;
      if (best_range <= near_m) {
        ++r.near_matched;
        r.max_near_error = std::max(r.max_near_error, best);
      }
    }
  }
  return r;
}

}  // namespace

TEST_CASE("noise-free sensor: every extracted pole within 2 cm of its true robot-frame position") {
  sim::WorldConfig w = sim::default_world();
  w.lidar.range_sigma_m = 0.0;
  w.lidar.resolution_m = 0.0;
  w.lidar.false_reflective_prob = 0.0;
  const Result r = run(w, 1, 3000, 4.0);
  REQUIRE(r.scans > 500);
  CHECK(r.unmatched == 0);
  REQUIRE(r.near_matched > 500);
  CHECK(r.max_near_error < 0.02);
  CHECK(std::sqrt(r.sum2 / r.matched) < 0.02);
}

TEST_CASE("default world as simulated (noise, 1 cm resolution, false returns, walkers)") {
  const sim::WorldConfig w = sim::default_world();
  const Result r = run(w, 3, 1000000, 3.0);
  REQUIRE(r.scans > 1000);
  const double rms = std::sqrt(r.sum2 / r.matched);
  MESSAGE("matched ", r.matched, " unmatched ", r.unmatched, " visible ", r.visible, " rms ", rms,
          " max(<=3 m) ", r.max_near_error);
  CHECK(rms < 0.02);
  CHECK(r.max_near_error < 0.04);  // 1 cm range noise on a few beams plus rounding
  // Most geometrically visible poles are extracted (far ones can slip between beams).
  CHECK(static_cast<double>(r.matched) > 0.6 * static_cast<double>(r.visible));
  // False reflective returns rarely survive as poles: well under one per scan.
  CHECK(static_cast<double>(r.unmatched) < 0.2 * static_cast<double>(r.scans));
}

TEST_CASE("busy warehouse: the standout test refuses strips and false returns, keeps the poles") {
  // Two 1 m reflective strips on the rack ends, seen edge-on from the ring, and 0.003 false
  // reflective returns per beam (platform/sim/suite/warehouse_busy.yaml).
  sim::WorldConfig w;
  std::string err;
  REQUIRE_MESSAGE(
      sim::load_world(std::string(POLESLAM_SUITE_DIR) + "/warehouse_busy.yaml", &w, &err), err);
  estimator::ReflectorConfig off;
  off.standout_search_beams = 0;
  const Result before = run(w, 1, 1000000, 3.0, off);
  const Result after = run(w, 1, 1000000, 3.0);
  MESSAGE("without the test: matched ", before.matched, " unmatched ", before.unmatched,
          "; with: matched ", after.matched, " unmatched ", after.unmatched, " in ", after.scans,
          " scans");
  REQUIRE(before.scans > 1000);
  CHECK(static_cast<double>(before.unmatched) > 0.5 * static_cast<double>(before.scans));
  // Most false observations go; true sightings lost are those cut by a walker or a rack edge.
  CHECK(static_cast<double>(after.unmatched) < 0.3 * static_cast<double>(before.unmatched));
  CHECK(static_cast<double>(after.matched) > 0.97 * static_cast<double>(before.matched));
  CHECK(std::sqrt(after.sum2 / after.matched) <= std::sqrt(before.sum2 / before.matched));
}
