// The feature simulator: line-tracking controller, slipping wheels with quantised encoders,
// observation-level scanner (noise, misses, occlusion, Poisson clutter). No code of the beam
// simulator's models is shared; only the counter-based draws (random.hpp) and the ray-segment
// helper are.
#include "sim/feature_simulator.hpp"

#include <algorithm>
#include <cmath>

#include "gyro_model.hpp"
#include "random.hpp"
#include "units/angle.hpp"

namespace poleslam::sim {
namespace {

using units::kPi;  // a constant, not a model: the simulators share no model code

double wrap(double a) {
  return std::atan2(std::sin(a), std::cos(a));
}

double clamp(double v, double lo, double hi) {
  return v < lo ? lo : (v > hi ? hi : v);
}

// Controller constants (documented in docs/eval.md). The robot aims at the line through the
// current segment: desired heading = segment heading - atan(kCrossTrackGain * offset), turn
// rate = kHeadingGain * heading error. It moves to the next segment kCornerCutM before the
// current one ends (a rounded corner), and turns on the spot when the heading error exceeds
// kTurnOnSpotRad.
constexpr double kCrossTrackGain = 1.5;  // 1/m
constexpr double kHeadingGain = 2.5;     // 1/s
constexpr double kCornerCutM = 0.6;
constexpr double kTurnOnSpotRad = 1.0;
// Clutter draws stop here whatever the Poisson tail says (features.clutter_per_scan <= 100).
constexpr int32_t kMaxClutter = 1000;

}  // namespace

struct FeatureSimulator::Impl {
  WorldConfig world;
  bool valid = false;
  detail::CounterRng rng;
  std::vector<Vec2> pts;  ///< waypoints over all laps (closed paths end at their start)
  size_t seg = 0;         ///< current segment pts[seg] -> pts[seg + 1]
  double x = 0.0, y = 0.0, th = 0.0;
  double v = 0.0, w = 0.0;
  double wheel_l = 0.0, wheel_r = 0.0;  ///< commanded cumulative wheel angles (rad)
  int64_t count_l = 0, count_r = 0;     ///< encoder counts of those angles
  uint64_t tick = 0;
  uint64_t ticks_per_scan = 1;
  uint64_t max_ticks = 0;
  uint64_t scan_index = 0;
  double path_len = 0.0;
  std::vector<FeatureObservation> obs;
  FeatureStats stats;
  double turn = 0.0;  ///< true heading change of the latest tick (slip included)
  detail::GyroModel gyro;

  Impl(const WorldConfig& wc, uint64_t seed)
      : world(wc), rng(seed), gyro(wc.gyro, detail::kStreamFeatureGyro) {
    std::string why;
    valid = validate_world(world, &why);
    if (!valid) return;
    for (int32_t lap = 0; lap < world.laps; ++lap) {
      for (const Vec2& p : world.path) pts.push_back(p);
    }
    if (world.closed) pts.push_back(world.path.front());
    for (size_t i = 1; i < pts.size(); ++i) {
      path_len += std::hypot(pts[i].x_m - pts[i - 1].x_m, pts[i].y_m - pts[i - 1].y_m);
    }
    x = pts[0].x_m;
    y = pts[0].y_m;
    th = wrap(world.start_theta_rad);
    const double dt = world.robot.control_period_s;
    ticks_per_scan = static_cast<uint64_t>(std::llround(world.lidar.scan_period_s / dt));
    // A robot that cannot reach the end (a controller oscillating at a corner) still stops.
    max_ticks = static_cast<uint64_t>(4.0 * path_len / world.robot.max_speed_mps / dt) + 10000;
    obs.reserve(64);
  }

  /// Along-track position, segment length and signed offset (left positive) of the robot
  /// relative to segment i.
  void segment_frame(size_t i, double* along, double* len, double* offset, double* heading) const {
    const double ex = pts[i + 1].x_m - pts[i].x_m, ey = pts[i + 1].y_m - pts[i].y_m;
    *len = std::hypot(ex, ey);
    const double ux = *len > 0.0 ? ex / *len : 1.0, uy = *len > 0.0 ? ey / *len : 0.0;
    const double rx = x - pts[i].x_m, ry = y - pts[i].y_m;
    *along = rx * ux + ry * uy;
    *offset = ux * ry - uy * rx;
    *heading = std::atan2(uy, ux);
  }

  void control(double dt) {
    const RobotConfig& r = world.robot;
    double along = 0.0, len = 0.0, offset = 0.0, heading = 0.0;
    segment_frame(seg, &along, &len, &offset, &heading);
    // Zero-length segments (a repeated waypoint) and passed corners move on.
    while (seg + 2 < pts.size() && along >= len - std::min(kCornerCutM, 0.5 * len)) {
      ++seg;
      segment_frame(seg, &along, &len, &offset, &heading);
    }
    const bool last = seg + 2 >= pts.size();
    const double remaining = last ? len - along : 1e9;
    double v_des = 0.0, w_des = 0.0;
    if (!(last && remaining < 0.02)) {
      const double desired = heading - std::atan(kCrossTrackGain * offset);
      const double err = wrap(desired - th);
      w_des = clamp(kHeadingGain * err, -r.max_yaw_rate_radps, r.max_yaw_rate_radps);
      if (std::fabs(err) < kTurnOnSpotRad) {
        v_des = r.max_speed_mps * std::cos(err);
        v_des = std::min(v_des, std::sqrt(2.0 * r.max_accel_mps2 * std::max(remaining, 0.0)));
      }
    }
    v = clamp(v_des, v - r.max_accel_mps2 * dt, v + r.max_accel_mps2 * dt);
    w = clamp(w_des, w - r.max_yaw_accel_radps2 * dt, w + r.max_yaw_accel_radps2 * dt);
  }

  /// At the end of the last segment and standing still.
  bool arrived() const {
    if (seg + 2 < pts.size() || std::fabs(v) >= 1e-3 || std::fabs(w) >= 1e-3) return false;
    double along = 0.0, len = 0.0, offset = 0.0, heading = 0.0;
    segment_frame(seg, &along, &len, &offset, &heading);
    return len - along < 0.02;
  }

  void drive(double dt) {
    const RobotConfig& r = world.robot;
    const double half = 0.5 * r.track_width_m;
    const double rot_l = (v - w * half) * dt / r.wheel_radius_m;
    const double rot_r = (v + w * half) * dt / r.wheel_radius_m;
    wheel_l += rot_l;
    wheel_r += rot_r;
    const double q = 2.0 * kPi / r.encoder_counts_per_rev;
    count_l = static_cast<int64_t>(std::floor(wheel_l / q));
    count_r = static_cast<int64_t>(std::floor(wheel_r / q));
    // The ground under each wheel moves by its rotation times the TRUE radius, times slip.
    const double true_l =
        r.wheel_radius_m * (1.0 + r.wheel_radius_error_rel + 0.5 * r.wheel_radius_diff_rel);
    const double true_r =
        r.wheel_radius_m * (1.0 + r.wheel_radius_error_rel - 0.5 * r.wheel_radius_diff_rel);
    const double slip_l = r.slip_sigma_rel * rng.normal(detail::kStreamFeatureSlip, tick, 0);
    const double slip_r = r.slip_sigma_rel * rng.normal(detail::kStreamFeatureSlip, tick, 1);
    const double d_l = rot_l * true_l * (1.0 + slip_l);
    const double d_r = rot_r * true_r * (1.0 + slip_r);
    const double ds = 0.5 * (d_l + d_r);
    const double dth = (d_r - d_l) / r.track_width_m;
    // Exact arc written as its chord: length ds * sin(dth/2) / (dth/2) along th + dth/2.
    const double half_turn = 0.5 * dth;
    const double chord = std::fabs(half_turn) < 1e-9 ? ds : ds * std::sin(half_turn) / half_turn;
    x += chord * std::cos(th + half_turn);
    y += chord * std::sin(th + half_turn);
    th = wrap(th + dth);
    turn = dth;
  }

  /// True when the straight line from the scanner to pole j's centre passes through a nearer
  /// pole or crosses a wall.
  bool hidden(size_t j, double sx, double sy, double range, double world_bearing) const {
    const double ux = std::cos(world_bearing), uy = std::sin(world_bearing);
    for (size_t k = 0; k < world.poles.size(); ++k) {
      if (k == j) continue;
      const Pole& p = world.poles[k];
      const double rx = p.centre.x_m - sx, ry = p.centre.y_m - sy;
      const double along = rx * ux + ry * uy;
      if (along <= 0.0 || along >= range) continue;
      if (std::fabs(ux * ry - uy * rx) < p.radius_m) return true;
    }
    const Vec2 s{sx, sy};
    const double reach = range - world.poles[j].radius_m;
    for (const Wall& wall : world.walls) {
      const double t = ray_segment(s, world_bearing, wall.a, wall.b);
      if (t > 0.0 && t < reach) return true;
    }
    return false;
  }

  void scan() {
    const LidarConfig& l = world.lidar;
    const FeatureSensorConfig& f = world.features;
    const double sx = x + std::cos(th) * l.mount_x_m - std::sin(th) * l.mount_y_m;
    const double sy = y + std::sin(th) * l.mount_x_m + std::cos(th) * l.mount_y_m;
    const double sth = th + l.mount_yaw_rad;
    const double half_fov = 0.5 * l.fov_rad;
    obs.clear();
    ++stats.scans;
    for (size_t j = 0; j < world.poles.size(); ++j) {
      const Pole& p = world.poles[j];
      const double dx = p.centre.x_m - sx, dy = p.centre.y_m - sy;
      const double range = std::hypot(dx, dy);
      const double world_bearing = std::atan2(dy, dx);
      const double bearing = wrap(world_bearing - sth);
      if (range < f.min_range_m || range > l.max_range_m || std::fabs(bearing) > half_fov) {
        continue;
      }
      ++stats.poles_in_view;
      const uint32_t idx = static_cast<uint32_t>(j);
      if (f.occlusion && hidden(j, sx, sy, range, world_bearing)) {
        ++stats.occluded;
        continue;
      }
      if (f.miss_prob > 0.0 &&
          rng.uniform(detail::kStreamFeatureMiss, scan_index, idx) < f.miss_prob) {
        ++stats.missed;
        continue;
      }
      FeatureObservation o;
      // A range noise draw below zero would need sigma_range > min_range; keep it positive.
      o.range_m = std::max(
          range + f.sigma_range_m * rng.normal(detail::kStreamFeatureRange, scan_index, idx), 1e-3);
      o.bearing_rad = bearing + f.sigma_bearing_rad *
                                    rng.normal(detail::kStreamFeatureBearing, scan_index, idx);
      o.pole_id = p.id;
      obs.push_back(o);
      ++stats.detected;
    }
    if (f.clutter_per_scan > 0.0) {
      // Poisson by inversion of its distribution function with one uniform.
      const double u = rng.uniform(detail::kStreamFeatureClutter, scan_index, 0);
      double term = std::exp(-f.clutter_per_scan);
      double cdf = term;
      int32_t n = 0;
      while (u > cdf && n < kMaxClutter) {
        ++n;
        term *= f.clutter_per_scan / n;
        cdf += term;
      }
      for (int32_t i = 0; i < n; ++i) {
        const uint32_t k = 1u + 2u * static_cast<uint32_t>(i);
        FeatureObservation o;
        o.bearing_rad =
            -half_fov + l.fov_rad * rng.uniform(detail::kStreamFeatureClutter, scan_index, k);
        o.range_m =
            f.min_range_m + (l.max_range_m - f.min_range_m) *
                                rng.uniform(detail::kStreamFeatureClutter, scan_index, k + 1);
        obs.push_back(o);
      }
      stats.clutter += n;
    }
    std::stable_sort(obs.begin(), obs.end(),
                     [](const FeatureObservation& a, const FeatureObservation& b) {
                       return a.bearing_rad < b.bearing_rad;
                     });
    ++scan_index;
  }

  bool step(SimTick* out) {
    if (!valid || tick >= max_ticks || (tick > 0 && arrived())) return false;
    const double dt = world.robot.control_period_s;
    control(dt);
    ++tick;
    const int64_t prev_l = count_l, prev_r = count_r;
    drive(dt);
    const bool has_scan = tick % ticks_per_scan == 0;
    if (has_scan) scan();
    const double gyro_radps = world.gyro.enabled ? gyro.read(rng, tick, turn, dt) : 0.0;
    if (out) {
      out->has_gyro = world.gyro.enabled;
      out->gyro_stamp_us =
          static_cast<uint64_t>(std::llround(static_cast<double>(tick - 1) * dt * 1e6));
      out->gyro_radps = gyro_radps;
      const double q = 2.0 * kPi / world.robot.encoder_counts_per_rev;
      out->stamp_us = static_cast<uint64_t>(std::llround(static_cast<double>(tick) * dt * 1e6));
      out->tick = tick;
      out->truth_x_m = x;
      out->truth_y_m = y;
      out->truth_theta_rad = th;
      out->left_wheel_angle_rad = static_cast<double>(count_l) * q;
      out->right_wheel_angle_rad = static_cast<double>(count_r) * q;
      out->left_increment_rad = static_cast<double>(count_l - prev_l) * q;
      out->right_increment_rad = static_cast<double>(count_r - prev_r) * q;
      out->v_mps = v;
      out->omega_radps = w;
      out->has_scan = has_scan;
    }
    return true;
  }
};

FeatureSimulator::FeatureSimulator(const WorldConfig& world, uint64_t seed)
    : impl_(std::make_unique<Impl>(world, seed)) {}
FeatureSimulator::~FeatureSimulator() = default;
FeatureSimulator::FeatureSimulator(FeatureSimulator&&) noexcept = default;
FeatureSimulator& FeatureSimulator::operator=(FeatureSimulator&&) noexcept = default;

bool FeatureSimulator::next(SimTick* out) {
  return impl_ && impl_->step(out);
}
const std::vector<FeatureObservation>& FeatureSimulator::observations() const {
  return impl_->obs;
}
const FeatureStats& FeatureSimulator::stats() const {
  return impl_->stats;
}
const WorldConfig& FeatureSimulator::world() const {
  return impl_->world;
}
double FeatureSimulator::path_length_m() const {
  return impl_->path_len;
}

}  // namespace poleslam::sim
