// The world simulator: pure-pursuit differential-drive robot, encoders, ray-cast LIDAR.
#include "sim/simulator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "gyro_model.hpp"
#include "random.hpp"
#include "units/angle.hpp"

namespace poleslam::sim {
namespace {

using units::kPi;
using units::kTwoPi;
using units::wrap_angle;

double clampd(double v, double lo, double hi) {
  return std::min(std::max(v, lo), hi);
}

/// Walker centre at time t: triangle wave between a and b.
Vec2 walker_at(const Walker& w, double t_s) {
  const double dx = w.b.x_m - w.a.x_m, dy = w.b.y_m - w.a.y_m;
  const double len = std::sqrt(dx * dx + dy * dy);
  if (len <= 0.0 || w.speed_mps <= 0.0) return w.a;
  const double period = 2.0 * len / w.speed_mps;
  double ph = std::fmod(t_s + w.phase_s, period);
  if (ph < 0.0) ph += period;
  double d = ph * w.speed_mps;
  if (d > len) d = 2.0 * len - d;
  return Vec2{w.a.x_m + dx * d / len, w.a.y_m + dy * d / len};
}

}  // namespace

int32_t LidarConfig::beam_count() const {
  if (!(step_rad > 0.0) || !(fov_rad >= 0.0)) return 0;
  const double n = std::floor(fov_rad / step_rad + 1e-6) + 1.0;
  if (!(n < 1e6)) return 0;
  return static_cast<int32_t>(n);
}

// Ray casts on a unit direction (dx, dy); the public helpers below take an angle.
static double cast_segment(Vec2 o, double dx, double dy, Vec2 p, Vec2 q) {
  const double ex = q.x_m - p.x_m, ey = q.y_m - p.y_m;
  // Solve o + t d = p + u e.
  const double den = dx * ey - dy * ex;
  if (std::fabs(den) < 1e-15) return -1.0;  // parallel: a grazing ray sees no surface
  const double wx = p.x_m - o.x_m, wy = p.y_m - o.y_m;
  const double t = (wx * ey - wy * ex) / den;
  const double u = (wx * dy - wy * dx) / den;
  if (t <= 0.0 || u < 0.0 || u > 1.0) return -1.0;
  return t;
}

static double cast_circle(Vec2 o, double dx, double dy, Vec2 c, double r) {
  const double fx = o.x_m - c.x_m, fy = o.y_m - c.y_m;
  const double b = fx * dx + fy * dy;
  const double cc = fx * fx + fy * fy - r * r;
  const double disc = b * b - cc;
  if (disc < 0.0) return -1.0;
  const double s = std::sqrt(disc);
  const double t0 = -b - s;
  if (t0 > 0.0) return t0;
  const double t1 = -b + s;
  return t1 > 0.0 ? t1 : -1.0;
}

double ray_segment(Vec2 o, double angle_rad, Vec2 p, Vec2 q) {
  return cast_segment(o, std::cos(angle_rad), std::sin(angle_rad), p, q);
}

double ray_circle(Vec2 o, double angle_rad, Vec2 c, double r) {
  return cast_circle(o, std::cos(angle_rad), std::sin(angle_rad), c, r);
}

bool validate_world(const WorldConfig& w, std::string* error) {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  auto fin = [](double v) { return std::isfinite(v); };
  if (w.path.size() < 2) return fail("path: needs at least 2 waypoints");
  for (size_t i = 0; i < w.path.size(); ++i)
    if (!fin(w.path[i].x_m) || !fin(w.path[i].y_m))
      return fail("path[" + std::to_string(i) + "]: not finite");
  if (w.laps < 1) return fail("laps: must be >= 1");
  if (!w.closed && w.laps != 1) return fail("laps: an open path (closed: false) is driven once");
  if (!fin(w.start_theta_rad)) return fail("start_theta_rad: not finite");
  for (size_t i = 0; i < w.walls.size(); ++i) {
    const Wall& s = w.walls[i];
    if (!fin(s.a.x_m) || !fin(s.a.y_m) || !fin(s.b.x_m) || !fin(s.b.y_m))
      return fail("walls[" + std::to_string(i) + "]: not finite");
  }
  for (size_t i = 0; i < w.poles.size(); ++i) {
    const Pole& p = w.poles[i];
    if (!fin(p.centre.x_m) || !fin(p.centre.y_m) || !(p.radius_m > 0.0) || !fin(p.radius_m))
      return fail("poles[" + std::to_string(i) + "]: bad centre or radius_m");
  }
  for (size_t i = 0; i < w.walkers.size(); ++i) {
    const Walker& k = w.walkers[i];
    if (!fin(k.a.x_m) || !fin(k.a.y_m) || !fin(k.b.x_m) || !fin(k.b.y_m) || !fin(k.phase_s) ||
        !(k.speed_mps >= 0.0) || !fin(k.speed_mps) || !(k.radius_m > 0.0) || !fin(k.radius_m))
      return fail("walkers[" + std::to_string(i) + "]: bad field");
  }
  const RobotConfig& r = w.robot;
  if (!(r.wheel_radius_m > 0.0) || !fin(r.wheel_radius_m)) return fail("robot.wheel_radius_m");
  if (!(r.track_width_m > 0.0) || !fin(r.track_width_m)) return fail("robot.track_width_m");
  if (!(r.max_speed_mps > 0.0) || !fin(r.max_speed_mps)) return fail("robot.max_speed_mps");
  if (!(r.max_yaw_rate_radps > 0.0) || !fin(r.max_yaw_rate_radps))
    return fail("robot.max_yaw_rate_radps");
  if (!(r.max_accel_mps2 > 0.0) || !fin(r.max_accel_mps2)) return fail("robot.max_accel_mps2");
  if (!(r.max_yaw_accel_radps2 > 0.0) || !fin(r.max_yaw_accel_radps2))
    return fail("robot.max_yaw_accel_radps2");
  if (!(r.lookahead_m > 0.0) || !fin(r.lookahead_m)) return fail("robot.lookahead_m");
  if (!(r.control_period_s >= 1e-4) || !(r.control_period_s <= 1.0))
    return fail("robot.control_period_s: must be in [1e-4, 1] s");
  if (!(r.encoder_counts_per_rev >= 1.0) || !fin(r.encoder_counts_per_rev))
    return fail("robot.encoder_counts_per_rev: must be >= 1");
  if (!(r.slip_sigma_rel >= 0.0) || !fin(r.slip_sigma_rel)) return fail("robot.slip_sigma_rel");
  if (!(std::fabs(r.wheel_radius_error_rel) < 0.5)) return fail("robot.wheel_radius_error_rel");
  if (!(std::fabs(r.wheel_radius_diff_rel) < 0.5)) return fail("robot.wheel_radius_diff_rel");
  const LidarConfig& l = w.lidar;
  if (!fin(l.mount_x_m) || !fin(l.mount_y_m) || !fin(l.mount_yaw_rad)) return fail("lidar.mount_*");
  if (!(l.fov_rad > 0.0) || !(l.fov_rad <= kTwoPi)) return fail("lidar.fov_rad: (0, 2 pi]");
  if (!(l.step_rad > 0.0) || !fin(l.step_rad)) return fail("lidar.step_rad: must be > 0");
  const int32_t n = l.beam_count();
  if (n < 1 || n > static_cast<int32_t>(hal::ScanFrame::kMaxBeams))
    return fail("lidar: fov_rad / step_rad gives more beams than hal::ScanFrame holds");
  if (!(l.max_range_m > 0.0) || !fin(l.max_range_m)) return fail("lidar.max_range_m");
  if (!(l.resolution_m >= 0.0) || !fin(l.resolution_m)) return fail("lidar.resolution_m");
  if (!(l.range_sigma_m >= 0.0) || !fin(l.range_sigma_m)) return fail("lidar.range_sigma_m");
  if (!(l.false_reflective_prob >= 0.0 && l.false_reflective_prob <= 1.0))
    return fail("lidar.false_reflective_prob: [0, 1]");
  if (!(l.dropout_prob >= 0.0 && l.dropout_prob <= 1.0)) return fail("lidar.dropout_prob: [0, 1]");
  const GyroConfig& g = w.gyro;
  if (!(g.rate_sigma_radps >= 0.0) || !(g.rate_sigma_radps <= 1.0))
    return fail("gyro.rate_sigma_radps: [0, 1] rad/s");
  if (!(std::fabs(g.bias_radps) <= 1.0)) return fail("gyro.bias_radps: [-1, 1] rad/s");
  if (!(g.bias_walk_radps_per_sqrt_s >= 0.0) || !(g.bias_walk_radps_per_sqrt_s <= 1.0))
    return fail("gyro.bias_walk_radps_per_sqrt_s: [0, 1]");
  if (!(std::fabs(g.scale_error_rel) < 0.5)) return fail("gyro.scale_error_rel: (-0.5, 0.5)");
  const FeatureSensorConfig& f = w.features;
  if (!(f.sigma_range_m >= 0.0) || !fin(f.sigma_range_m)) return fail("features.sigma_range_m");
  if (!(f.sigma_bearing_rad >= 0.0) || !(f.sigma_bearing_rad < 1.0))
    return fail("features.sigma_bearing_rad: [0, 1) rad");
  if (!(f.miss_prob >= 0.0 && f.miss_prob <= 1.0)) return fail("features.miss_prob: [0, 1]");
  // A Poisson mean above 100 false observations per scan is a typo, and its draw (exp(-mean))
  // would underflow.
  if (!(f.clutter_per_scan >= 0.0 && f.clutter_per_scan <= 100.0))
    return fail("features.clutter_per_scan: [0, 100]");
  if (!(f.min_range_m >= 0.0) || !(f.min_range_m < l.max_range_m))
    return fail("features.min_range_m: [0, lidar.max_range_m)");
  const double ratio = l.scan_period_s / r.control_period_s;
  if (!fin(ratio) || ratio < 0.999 || std::fabs(ratio - std::round(ratio)) > 1e-6)
    return fail("lidar.scan_period_s: must be a whole multiple of robot.control_period_s");
  return true;
}

void beam_masks(const hal::ScanFrame& f, uint8_t* reflective, uint8_t* valid) {
  const uint32_t n =
      f.beam_count <= hal::ScanFrame::kMaxBeams ? f.beam_count : hal::ScanFrame::kMaxBeams;
  for (uint32_t i = 0; i < n; ++i) {
    if (reflective) reflective[i] = (f.flags[i] & hal::kBeamReflective) ? 1 : 0;
    if (valid) valid[i] = (f.flags[i] & hal::kBeamValid) ? 1 : 0;
  }
}

int32_t count_visible_poles(const WorldConfig& w, double x, double y, double th) {
  const LidarConfig& l = w.lidar;
  const Vec2 s{x + std::cos(th) * l.mount_x_m - std::sin(th) * l.mount_y_m,
               y + std::sin(th) * l.mount_x_m + std::cos(th) * l.mount_y_m};
  const double sth = th + l.mount_yaw_rad;
  int32_t count = 0;
  for (size_t i = 0; i < w.poles.size(); ++i) {
    const Pole& p = w.poles[i];
    const double dx = p.centre.x_m - s.x_m, dy = p.centre.y_m - s.y_m;
    const double d = std::sqrt(dx * dx + dy * dy);
    if (d > l.max_range_m || d <= p.radius_m) continue;
    const double a = std::atan2(dy, dx);
    if (std::fabs(wrap_angle(a - sth)) > 0.5 * l.fov_rad) continue;
    const double ux = dx / d, uy = dy / d;
    const double t_pole = cast_circle(s, ux, uy, p.centre, p.radius_m);
    if (t_pole < 0.0) continue;
    bool hidden = false;
    for (const Wall& wall : w.walls) {
      const double t = cast_segment(s, ux, uy, wall.a, wall.b);
      if (t > 0.0 && t < t_pole) hidden = true;
    }
    for (size_t j = 0; j < w.poles.size() && !hidden; ++j) {
      if (j == i) continue;
      const double t = cast_circle(s, ux, uy, w.poles[j].centre, w.poles[j].radius_m);
      if (t > 0.0 && t < t_pole) hidden = true;
    }
    if (!hidden) ++count;
  }
  return count;
}

struct Simulator::Impl {
  WorldConfig world;
  bool valid = false;
  detail::CounterRng rng;
  hal::ScanFrame frame{};

  // Unrolled path: the loop repeated `laps` times and closed back to the first waypoint.
  std::vector<Vec2> pts;
  std::vector<double> cum;  ///< arc length at pts[i]
  double total_len = 0.0;
  double progress = 0.0;  ///< arc length of the projection of the robot onto the path
  size_t seg_hint = 0;

  double x = 0.0, y = 0.0, th = 0.0;
  double v = 0.0, w = 0.0;
  double phi_l = 0.0, phi_r = 0.0;    ///< true cumulative wheel angles
  double meas_l = 0.0, meas_r = 0.0;  ///< quantised readings
  uint64_t tick = 0;
  uint64_t ticks_per_scan = 1;
  uint64_t max_ticks = 0;
  uint32_t scan_counter = 0;
  bool done = false;
  double turn = 0.0;  ///< true heading change of the latest tick (slip included)
  detail::GyroModel gyro;

  Impl(const WorldConfig& wc, uint64_t seed)
      : world(wc), rng(seed), gyro(wc.gyro, detail::kStreamGyro) {
    std::string err;
    valid = validate_world(world, &err);
    if (!valid) return;
    for (int32_t lap = 0; lap < world.laps; ++lap)
      for (const Vec2& p : world.path) pts.push_back(p);
    if (world.closed) pts.push_back(world.path.front());
    cum.assign(pts.size(), 0.0);
    for (size_t i = 1; i < pts.size(); ++i) {
      const double dx = pts[i].x_m - pts[i - 1].x_m, dy = pts[i].y_m - pts[i - 1].y_m;
      cum[i] = cum[i - 1] + std::sqrt(dx * dx + dy * dy);
    }
    total_len = cum.back();
    x = pts[0].x_m;
    y = pts[0].y_m;
    th = wrap_angle(world.start_theta_rad);
    const double dt = world.robot.control_period_s;
    ticks_per_scan = static_cast<uint64_t>(std::llround(world.lidar.scan_period_s / dt));
    // Generous bound so a controller that cannot reach the goal still terminates.
    max_ticks = static_cast<uint64_t>(4.0 * total_len / world.robot.max_speed_mps / dt) + 10000;
  }

  Vec2 point_at(double s) const {
    s = clampd(s, 0.0, total_len);
    size_t i = seg_hint;
    while (i + 1 < pts.size() - 1 && cum[i + 1] < s) ++i;
    while (i > 0 && cum[i] > s) --i;
    const double len = cum[i + 1] - cum[i];
    const double f = len > 0.0 ? (s - cum[i]) / len : 0.0;
    return Vec2{pts[i].x_m + f * (pts[i + 1].x_m - pts[i].x_m),
                pts[i].y_m + f * (pts[i + 1].y_m - pts[i].y_m)};
  }

  /// Projects the robot onto the path near the current progress (window keeps the two laps
  /// apart); progress never moves backwards.
  void update_progress() {
    double best_d2 = std::numeric_limits<double>::infinity();
    double best_s = progress;
    size_t best_i = seg_hint;
    const double lo = progress - 1.0, hi = progress + 2.0 * world.robot.lookahead_m + 1.0;
    for (size_t i = 0; i + 1 < pts.size(); ++i) {
      if (cum[i + 1] < lo) continue;
      if (cum[i] > hi) break;
      const double ex = pts[i + 1].x_m - pts[i].x_m, ey = pts[i + 1].y_m - pts[i].y_m;
      const double len2 = ex * ex + ey * ey;
      double f = len2 > 0.0 ? ((x - pts[i].x_m) * ex + (y - pts[i].y_m) * ey) / len2 : 0.0;
      f = clampd(f, 0.0, 1.0);
      const double s = cum[i] + f * (cum[i + 1] - cum[i]);
      if (s < lo || s > hi) continue;
      const double px = pts[i].x_m + f * ex - x, py = pts[i].y_m + f * ey - y;
      const double d2 = px * px + py * py;
      if (d2 < best_d2) {
        best_d2 = d2;
        best_s = s;
        best_i = i;
      }
    }
    if (best_s > progress) {
      progress = best_s;
      seg_hint = best_i;
    }
  }

  void control(double dt) {
    const RobotConfig& r = world.robot;
    update_progress();
    const double remaining = total_len - progress;
    const Vec2 target = point_at(progress + r.lookahead_m);
    const double tx = target.x_m - x, ty = target.y_m - y;
    const double dist = std::sqrt(tx * tx + ty * ty);
    const double alpha = wrap_angle(std::atan2(ty, tx) - th);
    double v_des = r.max_speed_mps;
    double w_des = 0.0;
    if (dist < 1e-6) {
      v_des = 0.0;
    } else if (std::fabs(alpha) > 0.5 * kPi) {
      v_des = 0.0;  // target behind: turn on the spot
      w_des = alpha > 0.0 ? r.max_yaw_rate_radps : -r.max_yaw_rate_radps;
    } else {
      const double kappa = 2.0 * std::sin(alpha) / dist;
      if (std::fabs(kappa) * v_des > r.max_yaw_rate_radps)
        v_des = r.max_yaw_rate_radps / std::fabs(kappa);
      // Stop smoothly at the end of the path.
      v_des = std::min(v_des, std::sqrt(2.0 * r.max_accel_mps2 * std::max(remaining, 0.0)));
      w_des = kappa * v_des;
    }
    v = clampd(v_des, v - r.max_accel_mps2 * dt, v + r.max_accel_mps2 * dt);
    w = clampd(w_des, w - r.max_yaw_accel_radps2 * dt, w + r.max_yaw_accel_radps2 * dt);
    w = clampd(w, -r.max_yaw_rate_radps, r.max_yaw_rate_radps);
  }

  void move(double dt) {
    const RobotConfig& r = world.robot;
    const double b = r.track_width_m;
    // Wheel rotations the drive commands (it believes the nominal radius).
    const double dphi_l = (v - 0.5 * w * b) * dt / r.wheel_radius_m;
    const double dphi_r = (v + 0.5 * w * b) * dt / r.wheel_radius_m;
    phi_l += dphi_l;
    phi_r += dphi_r;
    const double rl =
        r.wheel_radius_m * (1.0 + r.wheel_radius_error_rel + 0.5 * r.wheel_radius_diff_rel);
    const double rr =
        r.wheel_radius_m * (1.0 + r.wheel_radius_error_rel - 0.5 * r.wheel_radius_diff_rel);
    const double sl = 1.0 + r.slip_sigma_rel * rng.normal(detail::kStreamSlip, tick, 0);
    const double sr = 1.0 + r.slip_sigma_rel * rng.normal(detail::kStreamSlip, tick, 1);
    const double dl = dphi_l * rl * sl;
    const double dr = dphi_r * rr * sr;
    const double ds = 0.5 * (dl + dr);
    const double dth = (dr - dl) / b;
    if (std::fabs(dth) < 1e-9) {
      x += ds * std::cos(th + 0.5 * dth);
      y += ds * std::sin(th + 0.5 * dth);
    } else {
      const double rad = ds / dth;
      x += rad * (std::sin(th + dth) - std::sin(th));
      y -= rad * (std::cos(th + dth) - std::cos(th));
    }
    th = wrap_angle(th + dth);
    turn = dth;
    const double q = kTwoPi / r.encoder_counts_per_rev;
    meas_l = std::floor(phi_l / q) * q;
    meas_r = std::floor(phi_r / q) * q;
  }

  void take_scan(uint64_t stamp_us) {
    const LidarConfig& l = world.lidar;
    const int32_t n = l.beam_count();
    const Vec2 s{x + std::cos(th) * l.mount_x_m - std::sin(th) * l.mount_y_m,
                 y + std::sin(th) * l.mount_x_m + std::cos(th) * l.mount_y_m};
    const double sth = th + l.mount_yaw_rad;
    const double t_s = static_cast<double>(stamp_us) * 1e-6;
    std::vector<Vec2> walkers;
    walkers.reserve(world.walkers.size());
    for (const Walker& k : world.walkers) walkers.push_back(walker_at(k, t_s));

    frame.host_stamp_us = stamp_us;
    frame.device_stamp_us = stamp_us;
    frame.device_time_raw_us = static_cast<uint32_t>(stamp_us);
    frame.scan_counter = scan_counter++;
    frame.telegram_counter = frame.scan_counter;
    frame.dropped_before = 0;
    frame.start_angle_rad = static_cast<float>(-0.5 * l.fov_rad);
    frame.step_rad = static_cast<float>(l.step_rad);
    frame.scan_frequency_hz = static_cast<float>(1.0 / l.scan_period_s);
    frame.beam_count = static_cast<uint16_t>(n);
    frame.has_rssi = true;
    const uint64_t scan_index = frame.scan_counter;
    for (int32_t i = 0; i < n; ++i) {
      // The same angle the consumer reconstructs from the float start/step.
      const double rel = static_cast<double>(frame.start_angle_rad) +
                         static_cast<double>(i) * static_cast<double>(frame.step_rad);
      const double a = sth + rel;
      const double dx = std::cos(a), dy = std::sin(a);
      double best = std::numeric_limits<double>::infinity();
      bool reflective = false;
      for (const Wall& wall : world.walls) {
        const double t = cast_segment(s, dx, dy, wall.a, wall.b);
        if (t > 0.0 && t < best) {
          best = t;
          reflective = wall.reflective;
        }
      }
      for (const Pole& p : world.poles) {
        const double t = cast_circle(s, dx, dy, p.centre, p.radius_m);
        if (t > 0.0 && t < best) {
          best = t;
          reflective = true;
        }
      }
      for (size_t k = 0; k < walkers.size(); ++k) {
        const double t = cast_circle(s, dx, dy, walkers[k], world.walkers[k].radius_m);
        if (t > 0.0 && t < best) {
          best = t;
          reflective = false;
        }
      }
      const uint32_t idx = static_cast<uint32_t>(i);
      uint8_t flags = 0;
      float range = 0.0f;
      double meas = best;
      if (std::isfinite(best)) {
        meas = best + l.range_sigma_m * rng.normal(detail::kStreamRange, scan_index, idx);
        if (l.resolution_m > 0.0) meas = std::round(meas / l.resolution_m) * l.resolution_m;
      }
      if (!std::isfinite(best) || meas > l.max_range_m) {
        flags = hal::kBeamOverRange;
      } else if (l.dropout_prob > 0.0 &&
                 rng.uniform(detail::kStreamDropout, scan_index, idx) < l.dropout_prob) {
        flags = hal::kBeamInvalid;
      } else {
        range = static_cast<float>(std::max(meas, 0.0));
        flags = hal::kBeamValid;
        if (!reflective && l.false_reflective_prob > 0.0 &&
            rng.uniform(detail::kStreamFalseReflective, scan_index, idx) < l.false_reflective_prob)
          reflective = true;
        if (reflective) flags |= hal::kBeamReflective;
      }
      frame.range_m[i] = range;
      frame.flags[i] = flags;
      frame.rssi[i] = (flags & hal::kBeamReflective) ? 900 : ((flags & hal::kBeamValid) ? 120 : 0);
    }
  }

  bool step(SimTick* out) {
    if (!valid || done) return false;
    const double dt = world.robot.control_period_s;
    if (total_len - progress < 0.01 && std::fabs(v) < 1e-3) {
      done = true;
      return false;
    }
    if (tick >= max_ticks) {
      done = true;
      return false;
    }
    ++tick;
    control(dt);
    const double prev_l = meas_l, prev_r = meas_r;
    move(dt);
    const uint64_t stamp_us =
        static_cast<uint64_t>(std::llround(static_cast<double>(tick) * dt * 1e6));
    const bool has_scan = (tick % ticks_per_scan) == 0;
    if (has_scan) take_scan(stamp_us);
    const double gyro_radps = world.gyro.enabled ? gyro.read(rng, tick, turn, dt) : 0.0;
    if (out) {
      out->has_gyro = world.gyro.enabled;
      out->gyro_stamp_us =
          static_cast<uint64_t>(std::llround(static_cast<double>(tick - 1) * dt * 1e6));
      out->gyro_radps = gyro_radps;
      out->stamp_us = stamp_us;
      out->tick = tick;
      out->truth_x_m = x;
      out->truth_y_m = y;
      out->truth_theta_rad = th;
      out->left_wheel_angle_rad = meas_l;
      out->right_wheel_angle_rad = meas_r;
      out->left_increment_rad = meas_l - prev_l;
      out->right_increment_rad = meas_r - prev_r;
      out->v_mps = v;
      out->omega_radps = w;
      out->has_scan = has_scan;
    }
    return true;
  }
};

Simulator::Simulator(const WorldConfig& world, uint64_t seed)
    : impl_(std::make_unique<Impl>(world, seed)) {}
Simulator::~Simulator() = default;
Simulator::Simulator(Simulator&&) noexcept = default;
Simulator& Simulator::operator=(Simulator&&) noexcept = default;

bool Simulator::next(SimTick* out) {
  return impl_->step(out);
}
const hal::ScanFrame& Simulator::scan() const {
  return impl_->frame;
}
const WorldConfig& Simulator::world() const {
  return impl_->world;
}
void Simulator::truth_pose(double* x_m, double* y_m, double* theta_rad) const {
  if (x_m) *x_m = impl_->x;
  if (y_m) *y_m = impl_->y;
  if (theta_rad) *theta_rad = impl_->th;
}
std::vector<Vec2> Simulator::walker_positions() const {
  std::vector<Vec2> out;
  const double t_s = static_cast<double>(impl_->tick) * impl_->world.robot.control_period_s;
  for (const Walker& k : impl_->world.walkers) out.push_back(walker_at(k, t_s));
  return out;
}
double Simulator::path_length_m() const {
  return impl_->total_len;
}
uint64_t Simulator::ticks() const {
  return impl_->tick;
}

}  // namespace poleslam::sim
