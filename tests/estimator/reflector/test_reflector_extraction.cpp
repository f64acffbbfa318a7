// Reflector extraction on constructed scans. The scans are ray-cast here (independently of the
// simulator) against circles and segments with exact ranges.
#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "estimator/reflector_extraction.hpp"
#include "units/angle.hpp"

using namespace poleslam::estimator;

namespace {

using poleslam::units::kPi;
constexpr int kBeams = 361;
constexpr float kStep = static_cast<float>(kPi / 360.0);  // 0.5 deg
constexpr float kStart = static_cast<float>(-kPi / 2.0);

struct Circle {
  double x, y, r;
  bool reflective = true;
};
struct Segment {
  double x0, y0, x1, y1;
  bool reflective = false;
};

/// A scan in the scanner frame: ranges to the nearest circle or segment, exact.
struct TestScan {
  std::vector<float> range = std::vector<float>(kBeams, 0.0f);
  std::vector<uint8_t> refl = std::vector<uint8_t>(kBeams, 0);
  std::vector<uint8_t> valid = std::vector<uint8_t>(kBeams, 0);

  TestScan(const std::vector<Circle>& circles, const std::vector<Segment>& segs) {
    for (int i = 0; i < kBeams; ++i) {
      const double a = static_cast<double>(kStart) + i * static_cast<double>(kStep);
      const double dx = std::cos(a), dy = std::sin(a);
      double best = std::numeric_limits<double>::infinity();
      bool r = false;
      for (const Circle& c : circles) {
        const double b = -(c.x * dx + c.y * dy);
        const double cc = c.x * c.x + c.y * c.y - c.r * c.r;
        const double disc = b * b - cc;
        if (disc < 0) continue;
        const double t = -b - std::sqrt(disc);
        if (t > 0 && t < best) {
          best = t;
          r = c.reflective;
        }
      }
      for (const Segment& s : segs) {
        const double ex = s.x1 - s.x0, ey = s.y1 - s.y0;
        const double den = dx * ey - dy * ex;
        if (std::fabs(den) < 1e-12) continue;
        const double t = (s.x0 * ey - s.y0 * ex) / den;
        const double u = (s.x0 * dy - s.y0 * dx) / den;
        if (t > 0 && u >= 0 && u <= 1 && t < best) {
          best = t;
          r = s.reflective;
        }
      }
      if (std::isfinite(best) && best < 8.0) {
        range[i] = static_cast<float>(best);
        valid[i] = 1;
        refl[i] = r ? 1 : 0;
      }
    }
  }

  RawScanView view() const {
    RawScanView v;
    v.beam_count = kBeams;
    v.start_angle_rad = kStart;
    v.step_rad = kStep;
    v.range_m = range.data();
    v.reflective = refl.data();
    v.valid = valid.data();
    v.stamp_us = 1234;
    return v;
  }
};

Circle pole_at(double range, double bearing) {
  return Circle{range * std::cos(bearing), range * std::sin(bearing), 0.025};
}

double obs_error(const Observation& o, double x, double y) {
  return std::hypot(o.range_m * std::cos(o.bearing_rad) - x,
                    o.range_m * std::sin(o.bearing_rad) - y);
}

}  // namespace

TEST_CASE("a single pole: centre within 1 cm for any bearing at 2 m; exact on a beam") {
  ReflectorConfig cfg;
  double worst = 0.0;
  for (int k = 0; k < 50; ++k) {
    const double bearing = -1.2 + 0.0487 * k;  // sweeps sub-step positions
    const Circle c = pole_at(2.0, bearing);
    TestScan s({c}, {});
    Scan out;
    ReflectorStats st;
    REQUIRE(extract_reflectors(s.view(), cfg, &out, &st) == Status::kOk);
    REQUIRE(out.count == 1);
    CHECK(out.stamp_us == 1234);
    CHECK(out.obs[0].known_id == -1);
    const double e = obs_error(out.obs[0], c.x, c.y);
    worst = std::max(worst, e);
    CHECK(e < 0.01);
  }
  CHECK(worst > 0.0);
  // Centred on beam 200 (bearing 10 deg): symmetric cluster, error only from float rounding.
  const double b200 = static_cast<double>(kStart) + 200 * static_cast<double>(kStep);
  const Circle c = pole_at(3.0, b200);
  TestScan s({c}, {});
  Scan out;
  REQUIRE(extract_reflectors(s.view(), cfg, &out, nullptr) == Status::kOk);
  REQUIRE(out.count == 1);
  CHECK(out.obs[0].range_m == doctest::Approx(3.0).epsilon(1e-4));  // radius corrected
  CHECK(out.obs[0].bearing_rad == doctest::Approx(b200).epsilon(1e-5));
}

TEST_CASE("a single pole at long range: error bounded by half a step sideways plus the radius") {
  ReflectorConfig cfg;
  for (double range : {4.0, 6.0, 7.5}) {
    for (int k = 0; k < 20; ++k) {
      const Circle c = pole_at(range, 0.3 + 0.00041 * k);
      TestScan s({c}, {});
      Scan out;
      REQUIRE(extract_reflectors(s.view(), cfg, &out, nullptr) == Status::kOk);
      if (out.count == 0) continue;  // a 5 cm pole can fall between two beams far away
      REQUIRE(out.count == 1);
      // Few beams hit a far pole: the centre is within half a step of the cluster's mid bearing,
      // and a grazing hit can be up to one radius farther than the pole's near face.
      CHECK(obs_error(out.obs[0], c.x, c.y) < std::hypot(0.5 * kStep * range, 0.025) + 0.005);
    }
  }
}

TEST_CASE("two poles side by side are separated; one behind another is split by range") {
  ReflectorConfig cfg;
  {
    TestScan s({Circle{3.0, -0.15, 0.025}, Circle{3.0, 0.15, 0.025}}, {});
    Scan out;
    REQUIRE(extract_reflectors(s.view(), cfg, &out, nullptr) == Status::kOk);
    REQUIRE(out.count == 2);
    CHECK(obs_error(out.obs[0], 3.0, -0.15) < 0.01);  // beam order: right to left
    CHECK(obs_error(out.obs[1], 3.0, 0.15) < 0.01);
  }
  {
    // Near pole at 2 m straight ahead; far pole at 3.5 m just beside it in angle, so the two
    // reflective runs touch (at most one beam between them) and only the range jump splits them.
    const Circle near_pole{2.0, 0.0, 0.025};
    const Circle far_pole = pole_at(3.5, 0.0125 + 0.0071 + 0.004);
    TestScan s({near_pole, far_pole}, {});
    int first_far = -1, last_near = -1;
    for (int i = 0; i < kBeams; ++i) {
      if (s.refl[i] && s.range[i] < 2.5f) last_near = i;
      if (s.refl[i] && s.range[i] > 3.0f && first_far < 0) first_far = i;
    }
    REQUIRE(last_near >= 0);
    REQUIRE(first_far >= 0);
    REQUIRE(first_far - last_near <= 2);  // within the gap tolerance
    Scan out;
    ReflectorStats st;
    REQUIRE(extract_reflectors(s.view(), cfg, &out, &st) == Status::kOk);
    CHECK(st.clusters == 2);
    // The far pole's run touches the near pole: from the beams it may be cut by it (its bearing
    // biased), so it does not stand out and is refused; the near pole stands in front of it.
    CHECK(st.rejected_flush == 1);
    REQUIRE(out.count == 1);
    CHECK(obs_error(out.obs[0], near_pole.x, near_pole.y) < 0.01);
    // Without the standout test both come out, split by the range jump.
    ReflectorConfig no_standout = cfg;
    no_standout.standout_search_beams = 0;
    REQUIRE(extract_reflectors(s.view(), no_standout, &out, &st) == Status::kOk);
    CHECK(st.rejected_flush == 0);
    REQUIRE(out.count == 2);
    CHECK(obs_error(out.obs[0], near_pole.x, near_pole.y) < 0.01);
    CHECK(obs_error(out.obs[1], far_pole.x, far_pole.y) < 0.02);
  }
}

TEST_CASE("standout: a reflective strip seen edge-on on a wall gives no pole; a free pole does") {
  // A wall 1 m to the left running away from the scanner, with a 1 m reflective strip 2 cm proud
  // of it from 4.6 to 5.6 m ahead (a safety strip on a rack end, passed at 1 m): the strip's beams
  // step away by about 0.25 m each, so the range gap splits it into one-beam clusters, each as
  // narrow as a 5 cm pole at 5 m. A free-standing pole stands 1 m in front of another wall.
  const std::vector<Segment> walls = {Segment{2.0, 1.0, 12.0, 1.0, false},
                                      Segment{4.6, 0.98, 5.6, 0.98, true},
                                      Segment{4.0, -3.0, 4.0, -0.2, false}};
  const Circle pole{3.0, -1.0, 0.025};
  TestScan s({pole}, walls);
  ReflectorConfig off;
  off.standout_search_beams = 0;
  Scan out;
  ReflectorStats st;
  REQUIRE(extract_reflectors(s.view(), off, &out, &st) == Status::kOk);
  // The failure this guards against: the strip passes as poles.
  CHECK(out.count >= 3);
  const int32_t strip_poles = out.count - 1;
  ReflectorConfig cfg;
  REQUIRE(extract_reflectors(s.view(), cfg, &out, &st) == Status::kOk);
  CHECK(st.rejected_flush == strip_poles);
  REQUIRE(out.count == 1);
  CHECK(obs_error(out.obs[0], pole.x, pole.y) < 0.02);  // within half a step at 3.2 m
}

TEST_CASE(
    "standout: a false return on a wall is flush with its neighbours; a pole cut by a "
    "nearer object is refused") {
  // A wall 5 m ahead, one beam reflective (a false return): its neighbours lie on the same
  // wall. With min_standout_m at the range noise the return is refused; a pole 1 m in front of
  // the same wall passes any such setting.
  TestScan wall({Circle{4.0, 1.5, 0.025}}, {Segment{5.0, -5, 5.0, 5, false}});
  wall.refl[180] = 1;
  wall.range[181] -= 0.004f;  // the neighbour 4 mm nearer: range noise
  ReflectorConfig cfg;
  cfg.min_standout_m = 0.02f;
  Scan out;
  ReflectorStats st;
  REQUIRE(extract_reflectors(wall.view(), cfg, &out, &st) == Status::kOk);
  CHECK(st.rejected_flush == 1);
  REQUIRE(out.count == 1);
  CHECK(obs_error(out.obs[0], 4.0, 1.5) < 0.01);
  // The default (0) refuses it too once a neighbour is nearer, and only then.
  REQUIRE(extract_reflectors(wall.view(), ReflectorConfig{}, &out, &st) == Status::kOk);
  CHECK(st.rejected_flush == 1);
  wall.range[181] += 0.008f;
  REQUIRE(extract_reflectors(wall.view(), ReflectorConfig{}, &out, &st) == Status::kOk);
  CHECK(st.rejected_flush == 0);
  CHECK(out.count == 2);

  // A pole at 3 m whose left half is hidden by a person (non-reflective) at 2 m: the visible
  // part's bearing is off by about a radius; the nearer neighbour refuses it.
  const Circle pole{3.0, 0.0, 0.025};
  const Circle person{2.0, 0.0 + 2.0 / 3.0 * 0.025 + 0.25, 0.25, false};
  TestScan cut({pole, person}, {});
  int hits = 0;
  for (int i = 0; i < kBeams; ++i) hits += (cut.refl[i] != 0) ? 1 : 0;
  REQUIRE(hits >= 1);  // part of the pole is still seen
  ReflectorConfig off;
  off.standout_search_beams = 0;
  REQUIRE(extract_reflectors(cut.view(), off, &out, &st) == Status::kOk);
  CHECK(out.count == 1);  // without the test it passes, biased
  REQUIRE(extract_reflectors(cut.view(), ReflectorConfig{}, &out, &st) == Status::kOk);
  CHECK(out.count == 0);
  CHECK(st.rejected_flush == 1);
  // Beyond standout_search_beams of dropouts or nothing in range, a side passes (no evidence).
  TestScan lone({pole}, {});
  REQUIRE(extract_reflectors(lone.view(), ReflectorConfig{}, &out, &st) == Status::kOk);
  CHECK(out.count == 1);
}

TEST_CASE("a wide reflective strip is rejected; a non-reflective wall gives nothing") {
  ReflectorConfig cfg;
  TestScan s({pole_at(2.0, 0.8)},
             {Segment{3.0, -0.5, 3.0, 0.5, true}, Segment{5, -8, 5, 8, false}});
  Scan out;
  ReflectorStats st;
  REQUIRE(extract_reflectors(s.view(), cfg, &out, &st) == Status::kOk);
  CHECK(st.rejected_width == 1);
  REQUIRE(out.count == 1);  // only the pole
  CHECK(obs_error(out.obs[0], 2.0 * std::cos(0.8), 2.0 * std::sin(0.8)) < 0.01);
  // A reflective strip only 4 cm wide looks like a pole: accepted (documented limitation).
  TestScan narrow_strip({}, {Segment{3.0, -0.02, 3.0, 0.02, true}});
  REQUIRE(extract_reflectors(narrow_strip.view(), cfg, &out, &st) == Status::kOk);
  CHECK(out.count == 1);
}

TEST_CASE("gaps: one missing beam inside a cluster is bridged; a wider gap splits it") {
  ReflectorConfig cfg;
  const Circle c{1.0, 0.0, 0.025};  // about 6 beams at 1 m
  TestScan s({c}, {});
  int first = -1, last = -1;
  for (int i = 0; i < kBeams; ++i)
    if (s.refl[i]) {
      if (first < 0) first = i;
      last = i;
    }
  REQUIRE(last - first >= 4);
  TestScan one_gap = s;
  one_gap.refl[first + 2] = 0;
  Scan out;
  ReflectorStats st;
  REQUIRE(extract_reflectors(one_gap.view(), cfg, &out, &st) == Status::kOk);
  CHECK(st.clusters == 1);
  REQUIRE(out.count == 1);
  CHECK(obs_error(out.obs[0], c.x, c.y) < 0.01);

  TestScan two_gap = s;
  two_gap.refl[first + 2] = 0;
  two_gap.refl[first + 3] = 0;
  REQUIRE(extract_reflectors(two_gap.view(), cfg, &out, &st) == Status::kOk);
  CHECK(st.clusters == 2);
  CHECK(st.rejected_narrow == 2);  // each half is too narrow for a pole at 1 m
  CHECK(out.count == 0);

  ReflectorConfig tolerant = cfg;
  tolerant.max_gap_beams = 2;
  REQUIRE(extract_reflectors(two_gap.view(), tolerant, &out, &st) == Status::kOk);
  CHECK(st.clusters == 1);
  CHECK(out.count == 1);

  // An invalid (no-echo) beam inside the cluster acts as a gap too.
  TestScan invalid_beam = s;
  invalid_beam.valid[first + 1] = 0;
  REQUIRE(extract_reflectors(invalid_beam.view(), cfg, &out, &st) == Status::kOk);
  CHECK(out.count == 1);
}

TEST_CASE("narrow: an isolated false reflective beam on a near wall is rejected, far accepted") {
  ReflectorConfig cfg;
  TestScan near_wall({}, {Segment{1.0, -5, 1.0, 5, false}});
  near_wall.refl[180] = 1;
  Scan out;
  ReflectorStats st;
  REQUIRE(extract_reflectors(near_wall.view(), cfg, &out, &st) == Status::kOk);
  CHECK(out.count == 0);
  CHECK(st.rejected_narrow == 1);
  TestScan far_wall({}, {Segment{5.0, -5, 5.0, 5, false}});
  far_wall.refl[180] = 1;
  REQUIRE(extract_reflectors(far_wall.view(), cfg, &out, &st) == Status::kOk);
  // Not too narrow for a pole at 5 m, and on exact ranges its neighbours on the wall are (by
  // a fraction of a millimetre) farther: it passes the default standout test too (below).
  CHECK(out.count == 1);
}

TEST_CASE("observations are in the scanner frame, bearings wrapped to (-pi, pi]") {
  // The filter applies the scanner mount (SensorModel::mount_*), so extraction must not: the pole
  // at (qx, qy) of the scanner frame comes out at that range and bearing.
  ReflectorConfig cfg;
  const double qx = 2.2, qy = 1.1;
  TestScan scan({Circle{qx, qy, 0.025}}, {});
  Scan out;
  REQUIRE(extract_reflectors(scan.view(), cfg, &out, nullptr) == Status::kOk);
  REQUIRE(out.count == 1);
  CHECK(obs_error(out.obs[0], qx, qy) < 0.01);
  CHECK(out.obs[0].range_m == doctest::Approx(std::hypot(qx, qy)).epsilon(0.005));
  CHECK(out.obs[0].bearing_rad == doctest::Approx(std::atan2(qy, qx)).epsilon(0.005));
  // A scanner whose beams start at +45 deg and run past +180 deg (an LMS1xx's -45..225 deg seen
  // with its x axis turned): the pole behind-left at 200 deg must come out near -160 deg.
  RawScanView v = scan.view();
  const float shift = static_cast<float>(kPi * 0.75);  // start at +45 deg
  v.start_angle_rad = kStart + shift;
  Scan turned;
  REQUIRE(extract_reflectors(v, cfg, &turned, nullptr) == Status::kOk);
  REQUIRE(turned.count == 1);
  const double expect = std::remainder(std::atan2(qy, qx) + shift, 2.0 * kPi);
  CHECK(turned.obs[0].bearing_rad > -kPi);
  CHECK(turned.obs[0].bearing_rad <= kPi);
  CHECK(turned.obs[0].bearing_rad == doctest::Approx(expect).epsilon(0.005));
  CHECK(turned.obs[0].range_m == out.obs[0].range_m);
}

TEST_CASE("a pole cut by the edge of the field is rejected") {
  ReflectorConfig cfg;
  TestScan s({pole_at(1.0, -kPi / 2)}, {});
  REQUIRE(s.refl[0] == 1);
  Scan out;
  ReflectorStats st;
  REQUIRE(extract_reflectors(s.view(), cfg, &out, &st) == Status::kOk);
  CHECK(out.count == 0);
  CHECK(st.rejected_edge == 1);
}

TEST_CASE("range limits") {
  ReflectorConfig cfg;
  cfg.max_range_m = 3.0f;
  TestScan s({pole_at(4.0, 0.1), pole_at(2.0, -0.3)}, {});
  Scan out;
  ReflectorStats st;
  REQUIRE(extract_reflectors(s.view(), cfg, &out, &st) == Status::kOk);
  CHECK(out.count == 1);
  CHECK(st.rejected_range == 1);
}

TEST_CASE("capacity: more poles than kMaxObservations are dropped and reported") {
  std::vector<Circle> poles;
  const int n = kMaxObservations + 5;
  for (int k = 0; k < n; ++k) poles.push_back(pole_at(2.0, -1.45 + 2.9 * k / (n - 1)));
  TestScan s(poles, {});
  ReflectorConfig cfg;
  Scan out;
  ReflectorStats st;
  CHECK(extract_reflectors(s.view(), cfg, &out, &st) == Status::kCapacity);
  CHECK(out.count == kMaxObservations);
  CHECK(st.dropped_capacity == 5);
  CHECK(st.accepted == n);
  // The kept ones are the first in beam order, and correct.
  CHECK(obs_error(out.obs[0], poles[0].x, poles[0].y) < 0.01);
}

TEST_CASE("malformed input is rejected without reading out of bounds") {
  TestScan s({pole_at(2.0, 0.0)}, {});
  ReflectorConfig cfg;
  Scan out;
  out.count = 7;
  RawScanView v = s.view();
  v.start_angle_rad = std::numeric_limits<float>::quiet_NaN();
  CHECK(extract_reflectors(v, cfg, &out, nullptr) == Status::kInvalidArgument);
  CHECK(out.count == 0);
  v = s.view();
  v.step_rad = std::numeric_limits<float>::infinity();
  CHECK(extract_reflectors(v, cfg, &out, nullptr) == Status::kInvalidArgument);
  v = s.view();
  v.step_rad = 0.0f;
  CHECK(extract_reflectors(v, cfg, &out, nullptr) == Status::kInvalidArgument);
  v = s.view();
  v.beam_count = -1;
  CHECK(extract_reflectors(v, cfg, &out, nullptr) == Status::kInvalidArgument);
  v = s.view();
  v.range_m = nullptr;
  CHECK(extract_reflectors(v, cfg, &out, nullptr) == Status::kInvalidArgument);
  v = s.view();
  v.reflective = nullptr;
  CHECK(extract_reflectors(v, cfg, &out, nullptr) == Status::kInvalidArgument);
  CHECK(extract_reflectors(s.view(), cfg, nullptr, nullptr) == Status::kInvalidArgument);
  ReflectorConfig bad = cfg;
  bad.pole_radius_m = 0.0f;
  CHECK(extract_reflectors(s.view(), bad, &out, nullptr) == Status::kInvalidArgument);
  bad = cfg;
  bad.max_range_gap_m = std::numeric_limits<float>::quiet_NaN();
  CHECK(extract_reflectors(s.view(), bad, &out, nullptr) == Status::kInvalidArgument);
  // An empty scan is fine.
  v = s.view();
  v.beam_count = 0;
  v.range_m = nullptr;
  CHECK(extract_reflectors(v, cfg, &out, nullptr) == Status::kOk);
  CHECK(out.count == 0);
  // valid == nullptr means every beam is a measurement.
  v = s.view();
  v.valid = nullptr;
  CHECK(extract_reflectors(v, cfg, &out, nullptr) == Status::kOk);
  CHECK(out.count == 1);
}

TEST_CASE("NaN or non-positive ranges on reflective beams are ignored and counted") {
  TestScan s({Circle{1.0, 0.0, 0.025}}, {});
  int first = -1;
  for (int i = 0; i < kBeams && first < 0; ++i)
    if (s.refl[i]) first = i;
  s.range[first + 1] = std::numeric_limits<float>::quiet_NaN();
  s.range[first + 3] = -1.0f;
  ReflectorConfig cfg;
  Scan out;
  ReflectorStats st;
  REQUIRE(extract_reflectors(s.view(), cfg, &out, &st) == Status::kOk);
  CHECK(st.invalid_beams == 2);
  REQUIRE(out.count == 1);  // the gaps are bridged (one beam each)
  CHECK(std::isfinite(out.obs[0].range_m));
  CHECK(obs_error(out.obs[0], 1.0, 0.0) < 0.01);
  // An all-NaN scan yields nothing.
  for (float& r : s.range) r = std::numeric_limits<float>::quiet_NaN();
  for (uint8_t& f : s.refl) f = 1;
  for (uint8_t& f : s.valid) f = 1;
  REQUIRE(extract_reflectors(s.view(), cfg, &out, &st) == Status::kOk);
  CHECK(out.count == 0);
  CHECK(st.invalid_beams == kBeams);
}

TEST_CASE("a negative beam step (scanners that sweep clockwise) works the same") {
  TestScan s({pole_at(2.0, 0.4)}, {});
  // Reverse the beam order and describe it with a negative step.
  TestScan r = s;
  for (int i = 0; i < kBeams; ++i) {
    r.range[i] = s.range[kBeams - 1 - i];
    r.refl[i] = s.refl[kBeams - 1 - i];
    r.valid[i] = s.valid[kBeams - 1 - i];
  }
  RawScanView v = r.view();
  v.start_angle_rad = -kStart;
  v.step_rad = -kStep;
  ReflectorConfig cfg;
  Scan out;
  REQUIRE(extract_reflectors(v, cfg, &out, nullptr) == Status::kOk);
  REQUIRE(out.count == 1);
  CHECK(obs_error(out.obs[0], 2.0 * std::cos(0.4), 2.0 * std::sin(0.4)) < 0.01);
}
