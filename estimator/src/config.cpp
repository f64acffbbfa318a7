#include <cmath>

#include "estimator/capacity.hpp"
#include "estimator/config.hpp"

namespace poleslam::estimator {
namespace {

bool finite_positive(float v) {
  return std::isfinite(v) && v > 0.0f;
}
bool finite_non_negative(float v) {
  return std::isfinite(v) && v >= 0.0f;
}

}  // namespace

Status validate(const FilterConfig& c, const char** why) {
  const char* dummy = nullptr;
  const char** w = (why != nullptr) ? why : &dummy;
#define PS_CHECK(cond, msg)            \
  do {                                 \
    if (!(cond)) {                     \
      *w = msg;                        \
      return Status::kInvalidArgument; \
    }                                  \
  } while (0)
  PS_CHECK(c.mode == Mode::kThesis || c.mode == Mode::kFastSlam1, "mode: unknown");
  PS_CHECK(c.particles >= 1 && c.particles <= kMaxParticles, "particles: must be 1..4194304");
  PS_CHECK(c.threads >= 1 && c.threads <= 256, "threads: must be 1..256");
  PS_CHECK(std::isfinite(c.initial_pose.x_m) && std::isfinite(c.initial_pose.y_m) &&
               std::isfinite(c.initial_pose.theta_rad),
           "initial_pose: not finite");
  PS_CHECK(finite_non_negative(c.initial_sigma_xy_m), "initial_sigma_xy_m: must be >= 0");
  PS_CHECK(finite_non_negative(c.initial_sigma_theta_rad), "initial_sigma_theta_rad: must be >= 0");
  PS_CHECK(finite_positive(c.geometry.wheel_radius_m), "geometry.wheel_radius_m: must be > 0");
  PS_CHECK(finite_positive(c.geometry.track_width_m), "geometry.track_width_m: must be > 0");
  const MotionNoise& n = c.motion;
  PS_CHECK(finite_non_negative(n.wheel_rel_sigma) && finite_non_negative(n.wheel_abs_sigma_rad) &&
               finite_non_negative(n.twist_v_rel) && finite_non_negative(n.twist_v_abs_mps) &&
               finite_non_negative(n.twist_w_rel) && finite_non_negative(n.twist_w_per_v) &&
               finite_non_negative(n.twist_w_abs_radps),
           "motion: noise parameters must be finite and >= 0");
  const SensorModel& s = c.sensor;
  PS_CHECK(std::isfinite(s.mount_x_m) && std::isfinite(s.mount_y_m) &&
               std::fabs(s.mount_x_m) <= 100.0f && std::fabs(s.mount_y_m) <= 100.0f,
           "sensor.mount_x_m / mount_y_m: must be finite, |value| <= 100 m");
  PS_CHECK(std::isfinite(s.mount_yaw_rad) && std::fabs(s.mount_yaw_rad) <= 6.2832f,
           "sensor.mount_yaw_rad: must be in [-2pi, 2pi]");
  PS_CHECK(finite_positive(s.sigma_range_m), "sensor.sigma_range_m: must be > 0");
  PS_CHECK(finite_positive(s.sigma_bearing_rad), "sensor.sigma_bearing_rad: must be > 0");
  PS_CHECK(finite_non_negative(s.min_range_m), "sensor.min_range_m: must be >= 0");
  PS_CHECK(finite_positive(s.max_range_m) && s.max_range_m > s.min_range_m,
           "sensor.max_range_m: must be > min_range_m");
  PS_CHECK(finite_positive(s.fov_rad) && s.fov_rad <= 6.2832f,
           "sensor.fov_rad: must be in (0, 2pi]");
  PS_CHECK(finite_non_negative(s.view_margin_m) && finite_non_negative(s.view_margin_rad),
           "sensor.view_margin: must be >= 0");
  const ThesisParams& t = c.thesis;
  PS_CHECK(finite_positive(t.association_gate_m), "thesis.association_gate_m: must be > 0");
  PS_CHECK(finite_positive(t.weight_sigma_bearing_rad),
           "thesis.weight_sigma_bearing_rad: must be > 0");
  PS_CHECK(finite_positive(t.weight_sigma_range_m), "thesis.weight_sigma_range_m: must be > 0");
  PS_CHECK(t.prune_min_seen >= 0 && t.prune_after_steps >= 0, "thesis.prune_*: must be >= 0");
  const FastSlamParams& f = c.fastslam;
  PS_CHECK(finite_positive(f.gate_mahalanobis2), "fastslam.gate_mahalanobis2: must be > 0");
  PS_CHECK(std::isfinite(f.new_landmark_mahalanobis2) &&
               f.new_landmark_mahalanobis2 >= f.gate_mahalanobis2,
           "fastslam.new_landmark_mahalanobis2: must be >= gate_mahalanobis2");
  PS_CHECK(
      std::isfinite(f.new_landmark_log_likelihood) && std::isfinite(f.unmatched_log_likelihood),
      "fastslam.*_log_likelihood: not finite");
  PS_CHECK(f.confirm_seen >= 1 && f.tentative_max_misses >= 1 && f.confirmed_max_misses >= 1,
           "fastslam.confirm_seen / *_max_misses: must be >= 1");
  // The map-full eviction ranks tentative landmarks by one packed integer (particle_new_slot).
  PS_CHECK(f.confirm_seen <= 128 && f.tentative_max_misses <= 65535,
           "fastslam.confirm_seen must be <= 128 and tentative_max_misses <= 65535");
  PS_CHECK(std::isfinite(f.resample_neff_ratio) && f.resample_neff_ratio >= 0.0f &&
               f.resample_neff_ratio <= 1.0f,
           "fastslam.resample_neff_ratio: must be in [0, 1]");
  PS_CHECK(finite_non_negative(f.noise_adapt_scans) && f.noise_adapt_scans <= 1.0e6f,
           "fastslam.noise_adapt_scans: must be in [0, 1e6]");
  PS_CHECK(std::isfinite(f.noise_adapt_max_scale) && f.noise_adapt_max_scale >= 1.0f &&
               f.noise_adapt_max_scale <= 100.0f,
           "fastslam.noise_adapt_max_scale: must be in [1, 100]");
  PS_CHECK(c.site.capacity >= 0 && c.site.capacity <= (1 << 20),
           "site.capacity: must be 0..1048576");
  PS_CHECK(finite_non_negative(c.site.recall_margin_m) && c.site.recall_margin_m <= 100.0f,
           "site.recall_margin_m: must be in [0, 100]");
  PS_CHECK(finite_non_negative(f.same_pole_m) && f.same_pole_m <= 10.0f,
           "fastslam.same_pole_m: must be in [0, 10]");
  PS_CHECK(c.map_full == MapFullPolicy::kDropObservation ||
               c.map_full == MapFullPolicy::kReplaceTentative ||
               c.map_full == MapFullPolicy::kReplaceStale,
           "map_full: unknown policy");
#undef PS_CHECK
  *w = nullptr;
  return Status::kOk;
}

}  // namespace poleslam::estimator
