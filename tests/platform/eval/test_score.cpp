// Scoring: RMSE and alignment on constructed trajectories with answers worked out here.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "eval/score.hpp"
#include "eval/svg_plot.hpp"
#include "units/angle.hpp"

using namespace poleslam::eval;

namespace {
using poleslam::units::kPi;
using poleslam::units::wrap_angle;

std::vector<PosePair> circle_pairs(int n, double rot, double tx, double ty, double noise) {
  std::vector<PosePair> out;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * kPi * i / n;
    TimedPose t{static_cast<uint64_t>(i) * 100000, 5 * std::cos(a), 3 * std::sin(a), a + kPi / 2};
    // Estimate = inverse transform of truth (so aligning estimate -> truth undoes it), plus a
    // deterministic +-noise zig-zag.
    const double c = std::cos(-rot), s = std::sin(-rot);
    const double x0 = t.x_m - tx, y0 = t.y_m - ty;
    TimedPose e{t.stamp_us, c * x0 - s * y0 + ((i % 2) ? noise : -noise), s * x0 + c * y0,
                wrap_angle(t.theta_rad - rot)};
    out.push_back(PosePair{e, t});
  }
  return out;
}
}  // namespace

TEST_CASE("pose RMSE: a constant offset gives that offset; alignment removes it") {
  std::vector<PosePair> p;
  for (int i = 0; i < 10; ++i) {
    TimedPose t{static_cast<uint64_t>(i), i * 1.0, 0.0, 0.0};
    TimedPose e = t;
    e.x_m += 0.03;
    e.y_m -= 0.04;  // |offset| = 0.05
    e.theta_rad = 0.02;
    p.push_back({e, t});
  }
  const TrajectoryScore s = score_trajectory(p);
  CHECK(s.count == 10);
  CHECK(s.pose_rmse_m == doctest::Approx(0.05));
  CHECK(s.max_error_m == doctest::Approx(0.05));
  CHECK(s.final_error_m == doctest::Approx(0.05));
  CHECK(s.heading_rmse_rad == doctest::Approx(0.02));
  CHECK(s.pose_rmse_aligned_m == doctest::Approx(0.0).epsilon(1e-9));
  CHECK(s.alignment.theta_rad == doctest::Approx(0.0).epsilon(1e-12));
  CHECK(s.alignment.tx_m == doctest::Approx(-0.03));
  CHECK(s.alignment.ty_m == doctest::Approx(0.04));
}

TEST_CASE("pose RMSE: mixed errors, computed independently") {
  // Errors (x, y): (0.1, 0), (0, 0.2), (-0.2, 0.2), (0, 0): squared 0.01, 0.04, 0.08, 0.
  const double ex[] = {0.1, 0.0, -0.2, 0.0}, ey[] = {0.0, 0.2, 0.2, 0.0};
  const double eh[] = {0.1, -0.1, 2 * kPi + 0.3, -2 * kPi};  // wrapped: 0.1, -0.1, 0.3, 0
  std::vector<PosePair> p;
  for (int i = 0; i < 4; ++i) {
    TimedPose t{0, 1.0 * i, 2.0 * i * i, 3.0};
    TimedPose e{0, t.x_m + ex[i], t.y_m + ey[i], t.theta_rad + eh[i]};
    p.push_back({e, t});
  }
  const TrajectoryScore s = score_trajectory(p);
  CHECK(s.pose_rmse_m == doctest::Approx(std::sqrt(0.13 / 4)));
  CHECK(s.heading_rmse_rad == doctest::Approx(std::sqrt((0.01 + 0.01 + 0.09) / 4)));
  CHECK(s.max_error_m == doctest::Approx(std::sqrt(0.08)));
  CHECK(s.final_error_m == doctest::Approx(0.0));
  CHECK(s.pose_rmse_aligned_m <= s.pose_rmse_m + 1e-12);  // alignment can only help
}

TEST_CASE("alignment recovers a known rotation and translation") {
  for (double rot : {0.3, -2.5, 3.1}) {
    CAPTURE(rot);
    const auto p = circle_pairs(72, rot, 1.5, -2.0, 0.0);
    const TrajectoryScore s = score_trajectory(p);
    CHECK(s.alignment.theta_rad == doctest::Approx(rot).epsilon(1e-9));
    CHECK(s.alignment.tx_m == doctest::Approx(1.5).epsilon(1e-9));
    CHECK(s.alignment.ty_m == doctest::Approx(-2.0).epsilon(1e-9));
    CHECK(s.pose_rmse_aligned_m < 1e-9);
    CHECK(s.heading_rmse_aligned_rad < 1e-9);
    CHECK(s.pose_rmse_m > 1.0);
    CHECK(s.heading_rmse_rad == doctest::Approx(std::fabs(rot)));
  }
  // With zig-zag noise of +-2 cm in x the aligned RMSE is at most the noise.
  const auto noisy = circle_pairs(72, 0.4, 0.5, 0.5, 0.02);
  const TrajectoryScore s = score_trajectory(noisy);
  CHECK(s.pose_rmse_aligned_m <= 0.02 + 1e-9);
  CHECK(s.pose_rmse_aligned_m > 0.015);
  CHECK(s.alignment.theta_rad == doctest::Approx(0.4).epsilon(1e-3));
}

TEST_CASE("align_rigid: degenerate inputs") {
  CHECK(align_rigid({}, {}).theta_rad == 0.0);
  const Rigid2 one = align_rigid({{1, 1}}, {{3, 4}});
  CHECK(one.theta_rad == 0.0);
  CHECK(one.tx_m == doctest::Approx(2));
  CHECK(one.ty_m == doctest::Approx(3));
  CHECK(score_trajectory({}).count == 0);
}

TEST_CASE("pair_by_time interpolates truth, including heading across +-pi") {
  std::vector<TimedPose> truth = {{0, 0, 0, 3.0}, {1000000, 1.0, 2.0, -3.0}};
  std::vector<TimedPose> est = {{250000, 0, 0, 0}, {2000000, 0, 0, 0}, {1050000, 0, 0, 0}};
  const auto pairs = pair_by_time(truth, est, 100000);
  REQUIRE(pairs.size() == 2);  // 2.0 s is beyond the 0.1 s extrapolation limit
  CHECK(pairs[0].truth.x_m == doctest::Approx(0.25));
  CHECK(pairs[0].truth.y_m == doctest::Approx(0.5));
  // 3.0 -> -3.0 the short way passes through pi: a quarter of the way = 3.0 + 0.25*(2pi-6).
  CHECK(pairs[0].truth.theta_rad == doctest::Approx(3.0 + 0.25 * (2 * kPi - 6.0)));
  CHECK(pairs[1].truth.x_m == doctest::Approx(1.0));  // clamped to the end
}

TEST_CASE("map score: found, spurious, RMSE to the nearest estimate") {
  std::vector<TrueLandmark> truth = {{1, 0, 0}, {2, 10, 0}, {3, 0, 10}, {4, 10, 10}};
  std::vector<EstLandmark> est;
  est.push_back({0.1, 0.0});    // matches 1 (0.1)
  est.push_back({10.0, 0.2});   // matches 2 (0.2)
  est.push_back({0.05, 0.0});   // nearer to 1 (0.05): takes 1; the 0.1 one becomes spurious
  est.push_back({5, 5});        // spurious, far from all
  est.push_back({10.0, 10.5});  // 0.5 from 4: outside the 0.3 m radius -> not found
  const MapScore m = score_map(truth, est, nullptr, 0.3);
  CHECK(m.landmarks_true == 4);
  CHECK(m.landmarks_estimated == 5);
  CHECK(m.landmarks_found == 2);  // 1 and 2
  CHECK(m.landmarks_spurious == 3);
  CHECK(m.match[0] == 2);
  CHECK(m.match[1] == 1);
  CHECK(m.match[2] == -1);
  CHECK(m.match[3] == -1);
  // Nearest estimate per true landmark: 0.05, 0.2, dist((0,10),(5,5)) = sqrt(50), 0.5.
  const double expect = std::sqrt((0.05 * 0.05 + 0.04 + 50.0 + 0.25) / 4.0);
  CHECK(m.map_rmse_m == doctest::Approx(expect));
  CHECK(m.matched_rmse_m == doctest::Approx(std::sqrt((0.05 * 0.05 + 0.04) / 2.0)));
}

TEST_CASE("map score: the alignment is applied to the estimates") {
  std::vector<TrueLandmark> truth = {{1, 1, 0}, {2, 0, 1}};
  // Estimates = inverse of (rotate +90 degrees, then shift by (5, 5)) applied to the truth.
  std::vector<EstLandmark> est = {{-5, 4}, {-4, 5}};
  const MapScore raw = score_map(truth, est, nullptr, 0.3);
  CHECK(raw.landmarks_found == 0);
  Rigid2 r;
  r.theta_rad = kPi / 2;
  r.tx_m = 5;
  r.ty_m = 5;
  const MapScore al = score_map(truth, est, &r, 0.3);
  CHECK(al.landmarks_found == 2);
  CHECK(al.landmarks_spurious == 0);
  CHECK(al.map_rmse_m < 1e-12);
}

TEST_CASE("map score: empty inputs") {
  const MapScore none = score_map({{1, 0, 0}}, {}, nullptr);
  CHECK(none.landmarks_found == 0);
  CHECK(std::isnan(none.map_rmse_m));
  const MapScore only_est = score_map({}, {{0, 0}}, nullptr);
  CHECK(only_est.landmarks_spurious == 1);
}

TEST_CASE("landmarks_from copies the estimate's map") {
  poleslam::estimator::Estimate e;
  e.landmark_count = 2;
  e.map[0].x_m = 1.5f;
  e.map[1].y_m = -2.0f;
  e.map[1].cov_xx = 0.01f;
  const auto l = landmarks_from(e);
  REQUIRE(l.size() == 2);
  CHECK(l[0].x_m == 1.5);
  CHECK(l[1].y_m == -2.0);
  CHECK(l[1].cov_xx == doctest::Approx(0.01));
  e.landmark_count = 1000;  // corrupt count is clamped
  CHECK(landmarks_from(e).size() == static_cast<size_t>(poleslam::estimator::kMaxLandmarks));
}

TEST_CASE("SVG: a dense path is thinned to visible vertices, its ends kept") {
  // GIVEN a 10 m straight path of 100,001 poses (0.1 mm apart) in a 1000 px wide plot
  PlotData d;
  d.walls = {{{0, 0}, {10, 0}, false}, {{10, 0}, {10, 5}, false}};
  for (int i = 0; i <= 100000; ++i) d.truth_path.push_back({1e-4 * i, 2.0});
  // AND a sparse path (1 m steps, tens of pixels apart)
  for (int i = 0; i <= 10; ++i) d.estimated_path.push_back({1.0 * i, 3.0});
  // WHEN it is drawn
  const std::string s = render_svg(d);
  auto vertices = [&](const char* id) {
    const size_t at = s.find("points=\"", s.find(std::string("id=\"") + id + "\""));
    const std::string pts = s.substr(at + 8, s.find('"', at + 8) - at - 8);
    return std::count(pts.begin(), pts.end(), ',');
  };
  // THEN the dense path keeps about one vertex per pixel (10 m = ~900 px), the
  // sparse one every vertex; both start and end where the data do
  CHECK(vertices("truth_path") < 2000);
  CHECK(vertices("truth_path") > 400);
  CHECK(vertices("estimated_path") == 11);
  const double scale = 1000.0 / 11.0;  // 0..10 m plus 5 % margins
  char last[64];
  std::snprintf(last, sizeof last, "%.2f,", (10.0 + 0.5) * scale);
  const size_t tp = s.find("id=\"truth_path\"");
  CHECK(s.find(last, tp) < s.find("/>", tp));
}

TEST_CASE("SVG: all layers present, ellipses for covariances, file errors reported") {
  PlotData d;
  d.title = "run <1> & co";
  d.walls = {{{0, 0}, {20, 0}, false}, {{20, 0}, {20, 12}, true}};
  d.true_landmarks = {{1, 2, 3}, {2, 5, 6}};
  d.truth_path = {{1, 1}, {2, 1}, {3, 2}};
  d.estimated_path = {{1, 1.1}, {2, 1.1}};
  d.estimated_map = {{2.01, 3.0, 0.0004, 0.0001, 0.0009, -1}, {5.0, 6.0}};
  const std::string s = render_svg(d);
  CHECK(s.find("<svg") != std::string::npos);
  CHECK(s.find("</svg>") != std::string::npos);
  CHECK(s.find("run &lt;1&gt; &amp; co") != std::string::npos);
  CHECK(s.find("id=\"truth_path\"") != std::string::npos);
  CHECK(s.find("id=\"estimated_path\"") != std::string::npos);
  auto count = [&](const std::string& what) {
    size_t n = 0, pos = 0;
    while ((pos = s.find(what, pos)) != std::string::npos) ++n, ++pos;
    return n;
  };
  CHECK(count("<circle") == 2);
  CHECK(count("<ellipse") == 1);  // only the landmark with a covariance
  // cov (4e-4, 1e-4; 1e-4, 9e-4) m^2: largest eigenvalue 6.5e-4 + sqrt(2.5e-7 + 1e-8).
  const double l1 = 6.5e-4 + std::sqrt(0.25 * 2.5e-7 * 4 / 4 + 1e-8);
  // x range of the data: 0..20 m plus 5 % margins each side -> 1000 px / 22 m.
  const double scale = 1000.0 / 22.0;
  const size_t e = s.find("<ellipse");
  double rx = 0, ry = 0;
  REQUIRE(std::sscanf(s.c_str() + s.find("rx=", e), "rx=\"%lf\" ry=\"%lf\"", &rx, &ry) == 2);
  CHECK(rx == doctest::Approx(3 * std::sqrt(l1) * scale).epsilon(0.01));
  d.ellipse_magnify = 10.0;
  const std::string big = render_svg(d);
  CHECK(big.find("ellipses x10") != std::string::npos);
  CHECK(count("stroke=\"#e69f00\"") == 1);  // the reflective wall
  std::string err;
  CHECK_FALSE(write_svg("/nonexistent/dir/plot.svg", d, &err));
  CHECK(err.find("/nonexistent/dir/plot.svg") == 0);
  const std::string path = "/tmp/poleslam_eval_test_plot.svg";
  REQUIRE(write_svg(path, d, &err));
  std::ifstream f(path);
  const std::string back((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  CHECK(back == render_svg(d));
  std::remove(path.c_str());
  CHECK(render_svg(PlotData{}).find("</svg>") != std::string::npos);  // empty data still valid
}

TEST_CASE("register_map recovers the rigid offset of a map, spurious estimates aside") {
  // GIVEN ten true landmarks and their estimates rotated by 0.1 rad and shifted, plus three
  // spurious estimates far from any landmark
  std::vector<TrueLandmark> truth;
  std::vector<EstLandmark> est;
  const double rot = 0.1, tx = 0.3, ty = -0.2;
  for (int i = 0; i < 10; ++i) {
    const double x = 1.7 * i - 6.0, y = (i % 3) * 2.1 - 2.0;
    truth.push_back(TrueLandmark{i, x, y});
    // est = R(-rot) (truth - t): registering est onto truth must find (rot, tx, ty)
    const double c = std::cos(-rot), s = std::sin(-rot);
    est.push_back(EstLandmark{c * (x - tx) - s * (y - ty), s * (x - tx) + c * (y - ty)});
  }
  est.push_back(EstLandmark{20.0, 20.0});
  est.push_back(EstLandmark{-20.0, 5.0});
  est.push_back(EstLandmark{0.0, 30.0});
  // WHEN registered from the identity
  const Rigid2 t = register_map(truth, est, Rigid2{}, 1.0);
  // THEN the offset is found and the map then scores perfectly
  CHECK(t.theta_rad == doctest::Approx(rot).epsilon(1e-9));
  CHECK(t.tx_m == doctest::Approx(tx).epsilon(1e-9));
  CHECK(t.ty_m == doctest::Approx(ty).epsilon(1e-9));
  const MapScore m = score_map(truth, est, &t);
  CHECK(m.landmarks_found == 10);
  CHECK(m.landmarks_spurious == 3);
  CHECK(m.map_rmse_m < 1e-9);
  // AND with fewer than two estimates within reach it keeps the initial transform
  const Rigid2 init{0.5, 1.0, 2.0};
  const Rigid2 kept = register_map(truth, {EstLandmark{100.0, 100.0}}, init, 1.0);
  CHECK(kept.theta_rad == 0.5);
  CHECK(kept.tx_m == 1.0);
}

TEST_CASE("landmarks_in_view: only poles inside the scanner's field from the true path") {
  poleslam::estimator::SensorModel sensor;
  sensor.max_range_m = 10.0f;
  sensor.min_range_m = 0.5f;
  sensor.fov_rad = static_cast<float>(kPi);  // 180 degrees, ahead
  sensor.mount_x_m = 4.0f;                   // the scanner 4 m ahead of the robot centre
  // The robot drives along +x from 0 to 10 m, heading 0.
  std::vector<PosePair> pairs;
  for (int k = 0; k <= 10; ++k) {
    PosePair p;
    p.truth = TimedPose{static_cast<uint64_t>(k) * 1000000u, static_cast<double>(k), 0.0, 0.0};
    p.est = p.truth;
    pairs.push_back(p);
  }
  const std::vector<TrueLandmark> truth = {
      {0, 20.0, 3.0},   // 6 m ahead of the scanner at the end: in view
      {1, 2.0, 0.0},    // behind the scanner (at x = 4..14) all the way, ahead of the centre
      {2, 5.0, 30.0},   // 30 m to the side: beyond max range
      {3, 24.5, 0.0},   // 10.5 m ahead of the last scanner pose: just beyond the range
      {4, 23.5, 0.0}};  // 9.5 m: in view
  int32_t never = -1;
  const std::vector<TrueLandmark> kept = landmarks_in_view(truth, pairs, sensor, &never);
  CHECK(never == 3);
  REQUIRE(kept.size() == 2u);
  CHECK(kept[0].id == 0);
  CHECK(kept[1].id == 4);
  // Without the mount the scanner is at the centre (x = 0..10): landmark 1 (x = 2) is ahead of
  // it at the start, and the far ones (0, 3, 4) are now beyond the range.
  sensor.mount_x_m = 0.0f;
  const std::vector<TrueLandmark> centre = landmarks_in_view(truth, pairs, sensor, &never);
  REQUIRE(centre.size() == 1u);
  CHECK(centre[0].id == 1);
  CHECK(never == 4);
  // Nothing scored: every landmark is kept (nothing to judge the view from).
  CHECK(landmarks_in_view(truth, {}, sensor, &never).size() == truth.size());
  CHECK(never == 0);
}
