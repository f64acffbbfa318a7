// runtime::Runtime: both motion policies, the odometry-only step, twist hold, raw scans through
// extraction, every refusal counted; checked on a filter that records its calls.
#include <doctest/doctest.h>

#include <cmath>
#include <string>
#include <vector>

#include "estimator/filter.hpp"
#include "runtime/runtime.hpp"
#include "units/angle.hpp"

using namespace poleslam;
using runtime::MotionPolicy;
using runtime::Runtime;
using runtime::RuntimeConfig;

namespace {

// Records every call; refuses a NaN motion or a scan whose first range is negative.
class RecordingFilter final : public estimator::Filter {
 public:
  struct Call {
    char kind;  // 'w' wheels, 't' twist, 'u' update
    uint64_t stamp_us;
    double a, b, c;
  };
  estimator::Status init(const estimator::FilterConfig& c) override {
    config_ = c;
    return estimator::Status::kOk;
  }
  estimator::Status reset(const estimator::Pose2&) override { return estimator::Status::kOk; }
  estimator::Status predict(const estimator::WheelInput& in) override {
    calls.push_back({'w', in.stamp_us, in.left_rad, in.right_rad, 0.0});
    if (std::isnan(in.left_rad)) return estimator::Status::kInvalidArgument;
    est_.stamp_us = in.stamp_us;
    return estimator::Status::kOk;
  }
  estimator::Status predict(const estimator::TwistInput& in) override {
    calls.push_back({'t', in.stamp_us, in.v_mps, in.omega_radps, in.dt_s});
    est_.stamp_us = in.stamp_us;
    return estimator::Status::kOk;
  }
  estimator::Status update(const estimator::Scan& s) override {
    calls.push_back({'u', s.stamp_us, static_cast<double>(s.count),
                     s.count > 0 ? s.obs[0].range_m : 0.0,
                     s.count > 0 ? s.obs[0].bearing_rad : 0.0});
    if (s.count > 0 && s.obs[0].range_m < 0.0f) return estimator::Status::kInvalidArgument;
    est_.stamp_us = s.stamp_us;
    return estimator::Status::kOk;
  }
  const estimator::Estimate& estimate() const override { return est_; }
  const estimator::FilterStats& stats() const override { return stats_; }
  const estimator::SiteMap& site_map() const override { return site_; }
  const estimator::FilterConfig& config() const override { return config_; }
  const char* backend_name() const override { return "recording"; }

  std::vector<Call> calls;

 private:
  estimator::Estimate est_;
  estimator::FilterStats stats_;
  estimator::SiteMap site_;
  estimator::FilterConfig config_;
};

struct Recorder final : runtime::Sink {
  void on_published(const runtime::Published& p) override {
    kinds.push_back(p.kind == runtime::StepKind::kScan ? 's' : 'o');
    stamps.push_back(p.stamp_us);
    ok.push_back(p.filter_ok);
    REQUIRE(p.estimate != nullptr);
  }
  std::string kinds;
  std::vector<uint64_t> stamps;
  std::vector<bool> ok;
};

estimator::Scan scan_at(uint64_t t, int poles) {
  estimator::Scan s;
  s.stamp_us = t;
  s.count = poles;
  for (int i = 0; i < poles; ++i) s.obs[i] = {2.0f + i, 0.1f * i, -1};
  return s;
}

}  // namespace

TEST_CASE("per-scan policy: the wheel increments between scans become one motion step") {
  RecordingFilter f;
  Recorder rec;
  Runtime rt(&f, RuntimeConfig{}, &rec);
  rt.on_wheels(20000, 0.1, 0.2);
  rt.on_wheels(40000, 0.1, 0.2);
  rt.on_wheels(60000, 0.1, 0.2);
  CHECK(f.calls.empty());  // nothing until the scan
  rt.on_scan(scan_at(60000, 2));
  REQUIRE(f.calls.size() == 2);
  CHECK(f.calls[0].kind == 'w');
  CHECK(f.calls[0].stamp_us == 60000);
  CHECK(f.calls[0].a == doctest::Approx(0.3));
  CHECK(f.calls[0].b == doctest::Approx(0.6));
  CHECK(f.calls[1].kind == 'u');
  CHECK(f.calls[1].a == 2.0);
  CHECK(rec.kinds == "s");
  CHECK(rt.stats().wheel_inputs == 3);
  CHECK(rt.stats().motion_steps == 1);
  CHECK(rt.stats().scans == 1);
}

TEST_CASE("per-input policy: every wheel increment is its own motion step") {
  RecordingFilter f;
  RuntimeConfig cfg;
  cfg.motion = MotionPolicy::kPerInput;
  Runtime rt(&f, cfg);
  rt.on_wheels(20000, 0.1, 0.2);
  rt.on_wheels(40000, 0.3, 0.4);
  rt.on_scan(scan_at(40000, 0));
  REQUIRE(f.calls.size() == 3);
  CHECK(f.calls[0].kind == 'w');
  CHECK(f.calls[0].stamp_us == 20000);
  CHECK(f.calls[1].a == doctest::Approx(0.3));
  CHECK(f.calls[2].kind == 'u');
  CHECK(rt.stats().motion_steps == 2);
  CHECK(rt.stats().empty_scans == 1);  // a scan that saw nothing is still a step
  MotionPolicy p;
  CHECK(runtime::parse_motion_policy("per_input", &p));
  CHECK(p == MotionPolicy::kPerInput);
  CHECK_FALSE(runtime::parse_motion_policy("sometimes", &p));
}

TEST_CASE(
    "scans stop: an odometry-only step publishes the motion (the thesis's withoutMeasurements)") {
  RecordingFilter f;
  Recorder rec;
  RuntimeConfig cfg;
  cfg.odometry_only_after_us = 250000;
  Runtime rt(&f, cfg, &rec);
  rt.on_wheels(20000, 0.1, 0.1);
  rt.on_scan(scan_at(100000, 1));
  rt.on_wheels(120000, 0.2, 0.2);
  rt.on_tick(300000);  // 200 ms since the scan: not yet
  CHECK(rec.kinds == "s");
  rt.on_tick(360000);  // 260 ms: the motion is published without a scan
  CHECK(rec.kinds == "so");
  CHECK(rec.stamps.back() == 360000);
  CHECK(f.calls.back().kind == 'w');
  CHECK(f.calls.back().a == doctest::Approx(0.2));
  rt.on_tick(700000);  // no new motion: nothing to publish
  CHECK(rec.kinds == "so");
  rt.on_wheels(720000, 0.1, 0.1);
  rt.on_tick(800000);  // only 440 ms since the last publication... but 250 ms have passed
  CHECK(rec.kinds == "soo");
  rt.on_scan(scan_at(900000, 1));
  CHECK(rec.kinds == "soos");
  CHECK(rt.stats().odometry_only_steps == 2);

  RuntimeConfig off;  // 0: never (log replays)
  Runtime quiet(&f, off, &rec);
  quiet.on_wheels(1000000, 0.1, 0.1);
  quiet.on_tick(9000000);
  CHECK(rec.kinds == "soos");
}

TEST_CASE("a twist is held until the next motion record or scan") {
  RecordingFilter f;
  Runtime rt(&f, RuntimeConfig{});
  rt.on_twist(1000000, 0.5, 0.1);
  rt.on_twist(1050000, 0.4, 0.0);   // applies the first for 50 ms
  rt.on_scan(scan_at(1100000, 0));  // applies the second for 50 ms, then the update
  REQUIRE(f.calls.size() == 3);
  CHECK(f.calls[0].kind == 't');
  CHECK(f.calls[0].a == doctest::Approx(0.5));
  CHECK(f.calls[0].c == doctest::Approx(0.05));
  CHECK(f.calls[1].a == doctest::Approx(0.4));
  CHECK(f.calls[1].stamp_us == 1100000);
  CHECK(rt.stats().twist_inputs == 2);
}

TEST_CASE("twist_delay_s: a twist moves the robot that long after its stamp") {
  // The same twists and scans, once with a 30 ms drive lag and once with the stamps shifted by
  // hand: the filter sees the same motion calls.
  estimator::FilterConfig cfg;
  cfg.geometry.twist_delay_s = 0.03f;
  RecordingFilter lag;
  REQUIRE(lag.init(cfg) == estimator::Status::kOk);
  Runtime rt(&lag, RuntimeConfig{});
  rt.on_twist(1000000, 0.5, 0.1);
  rt.on_twist(1050000, 0.4, 0.0);
  rt.on_scan(scan_at(1070000, 1));  // 0.5 from 1.03 to 1.07 s; the second is still queued
  rt.on_twist(1100000, 0.3, 0.2);
  rt.on_scan(scan_at(1140000, 1));  // 0.5 to 1.08, 0.4 to 1.13, 0.3 from 1.13 to 1.14
  rt.finish();                      // nothing left queued past 1.14 s

  RecordingFilter shifted;
  Runtime ref(&shifted, RuntimeConfig{});
  ref.on_twist(1030000, 0.5, 0.1);
  ref.on_scan(scan_at(1070000, 1));
  ref.on_twist(1080000, 0.4, 0.0);
  ref.on_twist(1130000, 0.3, 0.2);
  ref.on_scan(scan_at(1140000, 1));
  ref.finish();

  REQUIRE(lag.calls.size() == shifted.calls.size());
  for (size_t i = 0; i < lag.calls.size(); ++i) {
    CAPTURE(i);
    CHECK(lag.calls[i].kind == shifted.calls[i].kind);
    CHECK(lag.calls[i].stamp_us == shifted.calls[i].stamp_us);
    CHECK(lag.calls[i].a == shifted.calls[i].a);
    CHECK(lag.calls[i].b == shifted.calls[i].b);
    CHECK(lag.calls[i].c == shifted.calls[i].c);
  }
  CHECK(lag.calls[0].kind == 't');
  CHECK(lag.calls[0].stamp_us == 1070000);
  CHECK(lag.calls[0].c == doctest::Approx(0.04));
  CHECK(rt.stats().twist_inputs == 3);
  CHECK(rt.stats().twist_queue_overflows == 0);
}

TEST_CASE("twist_delay_s: more twists in flight than the queue holds are applied early, counted") {
  estimator::FilterConfig cfg;
  cfg.geometry.twist_delay_s = 1.0f;  // 1 s at 1 kHz: 1,000 in flight, the queue holds 256
  RecordingFilter f;
  REQUIRE(f.init(cfg) == estimator::Status::kOk);
  Runtime rt(&f, RuntimeConfig{});
  for (uint64_t k = 0; k < 300; ++k) rt.on_twist(1000000 + k * 1000, 0.1, 0.0);
  CHECK(rt.stats().twist_queue_overflows == 300 - Runtime::kTwistQueue);
  rt.on_scan(scan_at(1400000, 0));
  rt.finish();
  double travelled_s = 0.0;  // every twist but the last is held for its 1 ms
  for (const auto& c : f.calls)
    if (c.kind == 't') travelled_s += c.c;
  CHECK(travelled_s == doctest::Approx(0.299));
}

TEST_CASE("twist_delay_s: a long gap between scans is no queue overflow") {
  // 67 Hz twists, 0.16 s lag (11 in flight), 30 s without a scan: 2,000 twists, all due in turn.
  estimator::FilterConfig cfg;
  cfg.geometry.twist_delay_s = 0.16f;
  RecordingFilter f;
  REQUIRE(f.init(cfg) == estimator::Status::kOk);
  Runtime rt(&f, RuntimeConfig{});
  for (uint64_t k = 0; k < 2000; ++k) rt.on_twist(1000000 + k * 15000, 0.1, 0.0);
  rt.on_scan(scan_at(31000000, 0));
  CHECK(rt.stats().twist_queue_overflows == 0);
  double travelled_s = 0.0;
  for (const auto& c : f.calls)
    if (c.kind == 't') travelled_s += c.c;
  CHECK(travelled_s == doctest::Approx(31.0 - 1.16));  // from the first twist's time to the scan
}

namespace {
RuntimeConfig per_input() {
  RuntimeConfig rc;
  rc.motion = MotionPolicy::kPerInput;
  return rc;
}

estimator::FilterConfig gyro_config() {
  estimator::FilterConfig cfg;
  cfg.geometry.gyro_turn = true;
  cfg.geometry.gyro_timeout_s = 0.1f;
  return cfg;
}
}  // namespace

TEST_CASE("gyro_turn: the turn is the gyro's integral over each interval, the speed the twist's") {
  RecordingFilter f;
  REQUIRE(f.init(gyro_config()) == estimator::Status::kOk);
  Runtime rt(&f, RuntimeConfig{});
  rt.on_gyro(1000000, 0.2);
  rt.on_twist(1000000, 0.5, 9.0);   // the twist's omega is ignored
  rt.on_gyro(1020000, 0.4);         // 0.2 rad/s for 20 ms, then 0.4
  rt.on_twist(1050000, 0.3, 9.0);   // first interval: 0.2 * 0.02 + 0.4 * 0.03 = 0.016 rad
  rt.on_scan(scan_at(1100000, 0));  // second: 0.4 * 0.05 = 0.02 rad
  REQUIRE(f.calls.size() == 3);
  CHECK(f.calls[0].kind == 't');
  CHECK(f.calls[0].stamp_us == 1050000);
  CHECK(f.calls[0].a == doctest::Approx(0.5));
  CHECK(f.calls[0].b * f.calls[0].c == doctest::Approx(0.016));
  CHECK(f.calls[0].c == doctest::Approx(0.05));
  CHECK(f.calls[1].a == doctest::Approx(0.3));
  CHECK(f.calls[1].b == doctest::Approx(0.4));
  CHECK(rt.stats().gyro_inputs == 2);
  CHECK(rt.stats().gyro_fallback_steps == 0);
}

TEST_CASE("gyro_turn: wheel increments give the distance, the gyro the turn") {
  RecordingFilter f;
  estimator::FilterConfig cfg = gyro_config();
  cfg.geometry.wheel_radius_m = 0.1f;
  REQUIRE(f.init(cfg) == estimator::Status::kOk);
  Runtime rt(&f, RuntimeConfig{});
  rt.on_gyro(990000, -0.5);
  rt.on_wheels(1000000, 0.0, 0.0);  // the first increment has no interval: the wheels' own turn
  rt.on_scan(scan_at(1000000, 0));
  rt.on_wheels(1020000, 1.0, 3.0);  // 0.2 m over 40 ms in two increments (per scan: summed)
  rt.on_wheels(1040000, 1.0, 3.0);
  rt.on_scan(scan_at(1040000, 0));
  REQUIRE(f.calls.size() == 4);
  CHECK(f.calls[0].kind == 'w');
  CHECK(rt.stats().gyro_fallback_steps == 0);  // no interval to cover: nothing missed
  CHECK(f.calls[2].kind == 't');
  CHECK(f.calls[2].stamp_us == 1040000);
  CHECK(f.calls[2].a * f.calls[2].c == doctest::Approx(0.4));    // 0.1 m x (2 + 6) rad / 2
  CHECK(f.calls[2].b * f.calls[2].c == doctest::Approx(-0.02));  // -0.5 rad/s x 40 ms
}

TEST_CASE("gyro_turn: the turn before the first twist is not charged to it, delayed or not") {
  for (const float delay_s : {0.0f, 0.2f}) {
    CAPTURE(delay_s);
    estimator::FilterConfig cfg = gyro_config();
    cfg.geometry.twist_delay_s = delay_s;
    cfg.geometry.gyro_timeout_s = 1.0f;
    RecordingFilter f;
    REQUIRE(f.init(cfg) == estimator::Status::kOk);
    Runtime rt(&f, RuntimeConfig{});
    rt.on_gyro(900000, 0.2);  // turning in place before any motion input
    rt.on_twist(1000000, 0.5, 0.0);
    rt.on_gyro(1100000, 0.2);
    rt.on_scan(scan_at(1300000, 0));
    REQUIRE(!f.calls.empty());
    CHECK(f.calls[0].kind == 't');
    CHECK(f.calls[0].b == doctest::Approx(0.2));  // 0.2 rad/s over the twist's own interval
    CHECK(rt.stats().gyro_fallback_steps == 0);
  }
}

TEST_CASE("gyro_turn: a wheel interval longer than a twist may hold goes as pieces of one arc") {
  RecordingFilter f;
  estimator::FilterConfig cfg = gyro_config();
  cfg.geometry.gyro_timeout_s = 10.0f;
  cfg.geometry.wheel_radius_m = 0.1f;
  REQUIRE(f.init(cfg) == estimator::Status::kOk);
  Runtime rt(&f, per_input());
  rt.on_wheels(1000000, 0.0, 0.0);
  for (uint64_t k = 0; k <= 24; ++k) rt.on_gyro(1000000 + k * 500000, 0.01);
  rt.on_wheels(13000000, 12.0, 12.0);  // 1.2 m in 12 s: a scan dropout at 0.1 m/s
  rt.on_scan(scan_at(13000000, 0));
  double distance = 0.0, turn = 0.0, dt = 0.0;
  int twists = 0;
  for (const auto& c : f.calls) {
    if (c.kind != 't') continue;
    ++twists;
    distance += c.a * c.c;
    turn += c.b * c.c;
    dt += c.c;
    CHECK(c.c <= 10.0);
  }
  CHECK(twists == 3);
  CHECK(distance == doctest::Approx(1.2));
  CHECK(turn == doctest::Approx(0.12));
  CHECK(dt == doctest::Approx(12.0));
  CHECK(f.calls.back().stamp_us == 13000000);
}

TEST_CASE("gyro_turn: a wheel stamp that goes back re-counts no gyro turn") {
  RecordingFilter f;
  REQUIRE(f.init(gyro_config()) == estimator::Status::kOk);
  Runtime rt(&f, per_input());
  rt.on_gyro(990000, 1.0);
  for (const uint64_t t : {1000000, 1010000, 1020000, 1015000, 1030000}) {
    rt.on_gyro(t + 1, 1.0);
    rt.on_wheels(t, 0.1, 0.1);
  }
  double turn = 0.0;
  for (const auto& c : f.calls)
    if (c.kind == 't') turn += c.b * c.c;
  CHECK(turn == doctest::Approx(0.03));  // 1 rad/s from 1.00 to 1.03 s, once
  CHECK(rt.stats().gyro_fallback_steps == 1);
}

TEST_CASE("gyro_turn: standing still gives no turn and teaches the gyro's bias") {
  RecordingFilter f;
  REQUIRE(f.init(gyro_config()) == estimator::Status::kOk);  // gyro_bias_standstill_s 1 s
  Runtime rt(&f, per_input());
  const double bias = 0.003;
  uint64_t t = 1000000;
  for (int k = 0; k < 100; ++k, t += 20000) {  // 2 s still: the wheels do not move
    rt.on_gyro(t, bias);
    rt.on_wheels(t, 0.0, 0.0);
  }
  CHECK(rt.stats().gyro_bias_estimates == 1);
  CHECK(rt.gyro_bias_radps() == doctest::Approx(bias));
  for (const auto& c : f.calls)
    if (c.kind == 't') CHECK(c.b == 0.0);  // no turn while standing
  const size_t still_calls = f.calls.size();
  for (int k = 0; k < 50; ++k, t += 20000) {  // then a 0.1 rad/s turn, read with the bias
    rt.on_gyro(t, 0.1 + bias);
    rt.on_wheels(t, 0.02, 0.04);
  }
  REQUIRE(f.calls.size() > still_calls + 2);
  CHECK(f.calls.back().b == doctest::Approx(0.1));
  CHECK(rt.stats().gyro_bias_estimates == 1);
  // A second stop of 3 s reads 0.005 rad/s: the bias weighs both stops by their length; a stop
  // shorter than gyro_bias_standstill_s (0.5 s at 0.1 rad/s) changes nothing.
  for (int k = 0; k < 25; ++k, t += 20000) {
    rt.on_gyro(t, 0.1);
    rt.on_wheels(t, 0.0, 0.0);
  }
  rt.on_gyro(t, 0.0);
  rt.on_wheels(t, 0.02, 0.04);
  t += 20000;
  CHECK(rt.gyro_bias_radps() == doctest::Approx(bias));
  for (int k = 0; k < 151; ++k, t += 20000) {
    rt.on_gyro(t, 0.005);
    rt.on_wheels(t, 0.0, 0.0);
  }
  CHECK(rt.stats().gyro_bias_estimates == 2);
  CHECK(rt.gyro_bias_radps() == doctest::Approx((bias * 2.0 + 0.005 * 3.0) / 5.0).epsilon(0.02));
}

TEST_CASE("gyro_turn: readings that change between motion stamps are integrated exactly") {
  SUBCASE("the first wheel interval starts at the first wheel input") {
    RecordingFilter f;
    REQUIRE(f.init(gyro_config()) == estimator::Status::kOk);
    Runtime rt(&f, per_input());
    rt.on_gyro(990000, 0.0);
    rt.on_wheels(1000000, 0.0, 0.0);
    rt.on_gyro(1010000, 1.0);
    rt.on_wheels(1020000, 0.1, 0.1);
    REQUIRE(f.calls.back().kind == 't');
    CHECK(f.calls.back().b * f.calls.back().c == doctest::Approx(0.01));  // 0 to 1.01, then 1 rad/s
  }
  SUBCASE("a delayed twist run starts where its first twist takes effect") {
    estimator::FilterConfig cfg = gyro_config();
    cfg.geometry.twist_delay_s = 0.2f;
    cfg.geometry.gyro_timeout_s = 1.0f;
    RecordingFilter f;
    REQUIRE(f.init(cfg) == estimator::Status::kOk);
    Runtime rt(&f, RuntimeConfig{});
    rt.on_gyro(900000, 0.0);
    rt.on_twist(1000000, 0.5, 0.0);  // takes effect at 1.2 s
    rt.on_gyro(1300000, 1.0);
    rt.on_scan(scan_at(1400000, 0));
    REQUIRE(f.calls.front().kind == 't');
    CHECK(f.calls.front().b * f.calls.front().c == doctest::Approx(0.1));  // 1 rad/s, 1.3-1.4 s
  }
}

TEST_CASE("gyro_turn: after a gap, what was projected while the gyro was dead is no turn") {
  RecordingFilter f;
  REQUIRE(f.init(gyro_config()) == estimator::Status::kOk);  // timeout 0.1 s
  Runtime rt(&f, RuntimeConfig{});
  rt.on_gyro(1000000, 0.5);
  rt.on_twist(1000000, 0.5, 0.0);
  rt.on_twist(1050000, 0.5, 0.0);  // 0.025 rad
  rt.on_twist(2000000, 0.5, 0.0);  // the gyro dead since 1.1 s: the twist's own omega (0)
  rt.on_gyro(2000000, 0.0);        // back, after a gap
  rt.on_twist(2050000, 0.5, 0.0);  // 0 rad/s from 2.00 s: no turn
  REQUIRE(f.calls.size() == 3);
  CHECK(f.calls[0].b * f.calls[0].c == doctest::Approx(0.025));
  CHECK(f.calls[1].b == doctest::Approx(0.0));
  CHECK(f.calls[2].b == doctest::Approx(0.0));
  CHECK(rt.stats().gyro_fallback_steps == 1);
  CHECK(rt.stats().gyro_gaps == 1);
}

TEST_CASE("gyro_turn: a dead gyro falls back to the odometry's turn, counted, and resumes") {
  RecordingFilter f;
  REQUIRE(f.init(gyro_config()) == estimator::Status::kOk);  // timeout 0.1 s
  Runtime rt(&f, RuntimeConfig{});
  rt.on_twist(1000000, 0.5, 0.3);
  rt.on_scan(scan_at(1050000, 0));  // no gyro yet: the twist's omega
  CHECK(rt.stats().gyro_fallback_steps == 1);
  rt.on_gyro(1050000, 0.1);
  rt.on_scan(scan_at(1100000, 0));  // the gyro
  rt.on_scan(scan_at(1200000, 0));  // 150 ms after the last reading: dead
  CHECK(rt.stats().gyro_fallback_steps == 2);
  rt.on_gyro(1400000, -0.2);  // resumes after 350 ms: a gap
  CHECK(rt.stats().gyro_gaps == 1);
  rt.on_scan(scan_at(1450000, 0));  // reaches back into the gap: the twist's omega
  rt.on_scan(scan_at(1500000, 0));  // the gyro again
  CHECK(rt.stats().gyro_fallback_steps == 3);
  std::vector<double> omega;
  for (const auto& c : f.calls)
    if (c.kind == 't') omega.push_back(c.b);
  REQUIRE(omega.size() == 5);
  CHECK(omega[0] == doctest::Approx(0.3));
  CHECK(omega[1] == doctest::Approx(0.1));
  CHECK(omega[2] == doctest::Approx(0.3));
  CHECK(omega[3] == doctest::Approx(0.3));
  CHECK(omega[4] == doctest::Approx(-0.2));
}

TEST_CASE("gyro inputs that are not finite, too large or out of order are refused and counted") {
  RecordingFilter f;
  REQUIRE(f.init(gyro_config()) == estimator::Status::kOk);
  Runtime rt(&f, RuntimeConfig{});
  rt.on_gyro(1000000, 0.1);
  rt.on_gyro(1010000, std::nan(""));
  rt.on_gyro(1020000, 500.0);
  rt.on_gyro(1000000, 0.2);  // not later than the one before
  rt.on_twist(1000000, 0.5, 0.0);
  rt.on_scan(scan_at(1050000, 0));
  CHECK(rt.stats().gyro_inputs == 4);
  CHECK(rt.stats().rejected_gyro == 3);
  REQUIRE(f.calls.size() == 2);
  CHECK(f.calls[0].b == doctest::Approx(0.1));  // the accepted reading held throughout
}

TEST_CASE("gyro_turn off: gyro inputs are counted and change nothing") {
  RecordingFilter with;
  RecordingFilter without;
  Runtime a(&with, RuntimeConfig{});
  Runtime b(&without, RuntimeConfig{});
  a.on_gyro(1000000, 0.7);
  for (Runtime* rt : {&a, &b}) {
    rt->on_twist(1000000, 0.5, 0.1);
    rt->on_scan(scan_at(1050000, 0));
  }
  REQUIRE(with.calls.size() == without.calls.size());
  CHECK(with.calls[0].b == without.calls[0].b);
  CHECK(a.stats().gyro_inputs == 1);
  CHECK(a.stats().gyro_fallback_steps == 0);
}

TEST_CASE("refused inputs are counted and still published as failed steps") {
  RecordingFilter f;
  Recorder rec;
  Runtime rt(&f, RuntimeConfig{}, &rec);
  rt.on_wheels(20000, NAN, 0.0);
  estimator::Scan bad = scan_at(40000, 1);
  bad.obs[0].range_m = -1.0f;
  rt.on_scan(bad, 3);
  CHECK(rt.stats().rejected_motion == 1);
  CHECK(rt.stats().rejected_scans == 1);
  CHECK(rt.stats().overfull_scans == 1);
  CHECK(rt.stats().dropped_observations == 3);
  REQUIRE(rec.ok.size() == 1);
  CHECK_FALSE(rec.ok[0]);
}

TEST_CASE(
    "raw beams go through reflector extraction in the scanner frame; a bad frame is no scan") {
  RecordingFilter f;
  RuntimeConfig cfg;
  Runtime rt(&f, cfg);
  hal::ScanFrame frame{};
  frame.beam_count = 181;
  frame.start_angle_rad = -units::kHalfPiF;
  frame.step_rad = units::kDegToRadF;  // 1 deg
  for (int i = 0; i < frame.beam_count; ++i) {
    frame.range_m[i] = 6.0f;
    frame.flags[i] = hal::kBeamValid;
  }
  // A 5 cm pole 2 m straight ahead lights the middle beam.
  frame.range_m[90] = 1.975f;
  frame.flags[90] = hal::kBeamValid | hal::kBeamReflective;
  rt.on_wheels(10000, 0.1, 0.1);
  rt.on_raw_scan(frame, 20000);
  REQUIRE(f.calls.size() == 2);
  CHECK(f.calls[1].kind == 'u');
  CHECK(f.calls[1].a == 1.0);
  CHECK(f.calls[1].b == doctest::Approx(2.0).epsilon(0.01));  // range from the scanner
  CHECK(std::fabs(f.calls[1].c) < 0.01);
  CHECK(rt.stats().raw_scans == 1);
  CHECK(rt.stats().extracted == 1);

  frame.step_rad = 0.0f;  // malformed
  rt.on_wheels(30000, 0.1, 0.1);
  rt.on_raw_scan(frame, 40000);
  CHECK(rt.stats().rejected_raw_scans == 1);
  CHECK(f.calls.size() == 2);  // no update, and the motion is still pending
  rt.finish();
  CHECK(f.calls.size() == 3);
  CHECK(f.calls.back().kind == 'w');
}
