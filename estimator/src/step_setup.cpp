#include "estimator/step_setup.hpp"

#include <cmath>

#include "estimator/angle.hpp"

namespace poleslam::estimator {

UpdateParams make_update_params(const FilterConfig& c) {
  UpdateParams u{};
  u.mount_x_m = c.sensor.mount_x_m;
  u.mount_y_m = c.sensor.mount_y_m;
  // Exactly 1 and 0 for a zero yaw, so that an unmounted scanner gives the same bits as the
  // robot-centred maths.
  u.mount_cos = c.sensor.mount_yaw_rad == 0.0f ? 1.0f : cosf(c.sensor.mount_yaw_rad);
  u.mount_sin = c.sensor.mount_yaw_rad == 0.0f ? 0.0f : sinf(c.sensor.mount_yaw_rad);
  u.sigma_range_m = c.sensor.sigma_range_m;
  u.sigma_range_rel = c.sensor.sigma_range_rel;
  u.sigma_bearing_rad = c.sensor.sigma_bearing_rad;
  u.min_range_m = c.sensor.min_range_m;
  u.max_range_m = c.sensor.max_range_m;
  u.half_fov_rad = 0.5f * c.sensor.fov_rad;
  u.cos_half_fov_exact = u.half_fov_rad >= kPi ? -1.0f : cosf(u.half_fov_rad);
  const float half_view = 0.5f * c.sensor.fov_rad - c.sensor.view_margin_rad;
  u.cos_half_fov = half_view >= kPi ? -1.0f : (half_view <= 0.0f ? 1.0f : cosf(half_view));
  u.view_margin_m = c.sensor.view_margin_m;
  u.gate_d2 = c.fastslam.gate_mahalanobis2;
  u.new_d2 = c.fastslam.new_landmark_mahalanobis2;
  u.same_pole2 = c.fastslam.same_pole_m * c.fastslam.same_pole_m;
  u.new_log_lik = c.fastslam.new_landmark_log_likelihood;
  u.unmatched_log_lik = c.fastslam.unmatched_log_likelihood;
  u.new_margin = c.fastslam.new_landmark_margin;
  u.confirm_seen = c.fastslam.confirm_seen;
  u.tentative_max_misses = c.fastslam.tentative_max_misses;
  u.confirmed_max_misses = c.fastslam.confirmed_max_misses;
  u.map_full = c.map_full;
  u.residual_stats = c.fastslam.noise_adapt_scans > 0.0f ? 1 : 0;
  u.thesis_gate_m = c.thesis.association_gate_m;
  u.thesis_sigma_bearing_rad = c.thesis.weight_sigma_bearing_rad;
  u.thesis_sigma_range_m = c.thesis.weight_sigma_range_m;
  u.thesis_prune_min_seen = c.thesis.prune_min_seen;
  u.thesis_prune_after = c.thesis.prune_after_steps;
  u.thesis_log_norm = logf(c.thesis.weight_sigma_bearing_rad * 2.5066282746f) +
                      logf(c.thesis.weight_sigma_range_m * 2.5066282746f);
  return u;
}

int32_t make_scan_context(const Scan& scan, const SensorModel& sensor, uint32_t scan_index,
                          ScanContext* out) {
  out->scan_index = scan_index;
  out->count = 0;
  out->recall.count = 0;  // the backend fills it from the site map
  int32_t skipped = 0;
  const int32_t n = scan.count < kMaxObservations ? scan.count : kMaxObservations;
  for (int32_t j = 0; j < n; ++j) {
    const Observation& o = scan.obs[j];
    if (!std::isfinite(o.range_m) || !std::isfinite(o.bearing_rad) ||
        o.range_m < sensor.min_range_m || o.range_m > sensor.max_range_m ||
        std::fabs(o.bearing_rad) > kTwoPi) {
      ++skipped;
      continue;
    }
    const int32_t k = out->count++;
    const float b = wrap_angle(o.bearing_rad);
    out->range_m[k] = o.range_m;
    out->bearing_rad[k] = b;
    const float cb = std::cos(b);
    const float sb = std::sin(b);
    out->cx_m[k] = o.range_m * cb;
    out->cy_m[k] = o.range_m * sb;
    out->ux[k] = cb;
    out->uy[k] = sb;
    out->known_id[k] = o.known_id;
  }
  return skipped;
}

}  // namespace poleslam::estimator
