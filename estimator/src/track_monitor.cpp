// The track monitor: every observation against the reported estimate (track_monitor.hpp).
#include "estimator/track_monitor.hpp"

#include <cmath>
#include <limits>

#include "estimator/sensor_pose.hpp"
#include "estimator/step_setup.hpp"

namespace poleslam::estimator {

void TrackMonitor::configure(const FilterConfig& config) {
  u_ = make_update_params(config);
  p_ = config.track;
  sigma_range_m_ = config.sensor.sigma_range_m;
  sigma_range_rel_ = config.sensor.sigma_range_rel;
  sigma_bearing_rad_ = config.sensor.sigma_bearing_rad;
  reset();
}

void TrackMonitor::reset() {
  q_ = TrackQuality{};
  q_.explained_ratio = std::numeric_limits<double>::quiet_NaN();
}

void TrackMonitor::observe(const Scan& scan, const Estimate& e) {
  // The scanner in the world, from the reported (mean) pose.
  const double th = e.pose.theta_rad;
  const double c = std::cos(th);
  const double s = std::sin(th);
  const double sx = e.pose.x_m + c * u_.mount_x_m - s * u_.mount_y_m;
  const double sy = e.pose.y_m + s * u_.mount_x_m + c * u_.mount_y_m;
  const double yaw =
      th + std::atan2(static_cast<double>(u_.mount_sin), static_cast<double>(u_.mount_cos));
  const double sc = std::cos(yaw);
  const double ss = std::sin(yaw);
  const int32_t n = e.landmark_count < kMaxLandmarks ? e.landmark_count : kMaxLandmarks;

  // Counted only when the estimate expects a confirmed landmark in view (the filter's rule).
  bool expects = false;
  for (int32_t k = 0; k < n && !expects; ++k) {
    const double wx = e.map[k].x_m - sx;
    const double wy = e.map[k].y_m - sy;
    expects = sensor_expects(static_cast<float>(sc * wx + ss * wy),
                             static_cast<float>(-ss * wx + sc * wy), u_);
  }
  if (!expects) return;

  const int32_t count = scan.count < kMaxObservations ? scan.count : kMaxObservations;
  const double sb2 = static_cast<double>(sigma_bearing_rad_) * sigma_bearing_rad_;
  bool counted = false;
  for (int32_t j = 0; j < count; ++j) {
    const Observation& o = scan.obs[j];
    if (!std::isfinite(o.range_m) || !std::isfinite(o.bearing_rad) || o.range_m < u_.min_range_m ||
        o.range_m > u_.max_range_m) {
      continue;  // the filter refused it too (make_scan_context)
    }
    const double r = o.range_m;
    const double a = yaw + o.bearing_rad;
    const double ca = std::cos(a);
    const double sa = std::sin(a);
    const double zx = sx + r * ca;
    const double zy = sy + r * sa;
    // Observation noise in the world frame: range along (ca, sa), r sigma_b across.
    const double sr = sigma_range_m_ + sigma_range_rel_ * r;
    const double vr = sr * sr;
    const double vt = r * r * sb2;
    double cxx = vr * ca * ca + vt * sa * sa;
    double cxy = (vr - vt) * ca * sa;
    double cyy = vr * sa * sa + vt * ca * ca;
    // The pose's covariance moved to the observed point: d(point)/d(x, y, theta) = [I | t] with
    // t the point's offset from the robot turned by 90 degrees.
    const double tx = -(zy - e.pose.y_m);
    const double ty = zx - e.pose.x_m;
    const double(&P)[3][3] = e.cov;
    cxx += P[0][0] + 2.0 * tx * P[0][2] + tx * tx * P[2][2];
    cxy += P[0][1] + tx * P[1][2] + ty * P[0][2] + tx * ty * P[2][2];
    cyy += P[1][1] + 2.0 * ty * P[1][2] + ty * ty * P[2][2];
    bool explained = false;
    for (int32_t k = 0; k < n && !explained; ++k) {
      const MapLandmark& l = e.map[k];
      const double a00 = cxx + l.cov_xx;
      const double a01 = cxy + l.cov_xy;
      const double a11 = cyy + l.cov_yy;
      const double det = a00 * a11 - a01 * a01;
      if (!(det > 0.0)) continue;
      const double dx = zx - l.x_m;
      const double dy = zy - l.y_m;
      const double d2 = (a11 * dx * dx - 2.0 * a01 * dx * dy + a00 * dy * dy) / det;
      explained = d2 <= p_.gate_mahalanobis2;
    }
    if (explained) {
      ++q_.observations_explained;
    } else {
      ++q_.observations_unexplained;
    }
    // A running mean until the window is full, then the moving average.
    const uint64_t judged = q_.observations_explained + q_.observations_unexplained;
    const double w = static_cast<double>(judged) < p_.window_observations
                         ? 1.0 / static_cast<double>(judged)
                         : 1.0 / p_.window_observations;
    const double x = explained ? 1.0 : 0.0;
    q_.explained_ratio = q_.judged ? q_.explained_ratio + w * (x - q_.explained_ratio) : x;
    q_.judged = true;
    counted = true;
  }
  if (!counted) return;
  ++q_.scans_counted;
  const uint64_t judged = q_.observations_explained + q_.observations_unexplained;
  // Judged only once a window's worth of observations is in: one unexplained first sighting
  // must not flag a fresh track.
  const bool full = static_cast<double>(judged) >= p_.window_observations;
  if (full && q_.explained_ratio < q_.min_explained_ratio) {
    q_.min_explained_ratio = q_.explained_ratio;
  }
  const bool now = full && q_.explained_ratio < p_.degraded_below;
  if (now) {
    ++q_.scans_degraded;
    if (!q_.degraded) ++q_.episodes;
    if (q_.scans_degraded == 1) q_.first_degraded_us = scan.stamp_us;
  }
  q_.degraded = now;
}

}  // namespace poleslam::estimator
