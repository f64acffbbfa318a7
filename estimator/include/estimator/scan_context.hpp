// estimator/scan_context.hpp: per-scan data shared by all particles (computed once per scan).
#pragma once

#include <cstdint>

#include "estimator/capacity.hpp"
#include "estimator/config.hpp"

namespace poleslam::estimator {

/// Archived site landmarks near the scanner for this scan (SiteMap::recall): a particle whose
/// map lacks one of them (by uid) restores it, instead of starting a new landmark, when an
/// unmatched observation falls inside its gate. Fixed capacity, nearest first.
constexpr int32_t kMaxRecall = 32;
struct RecallList {
  int32_t count = 0;
  float x_m[kMaxRecall];
  float y_m[kMaxRecall];
  float pxx[kMaxRecall];
  float pxy[kMaxRecall];
  float pyy[kMaxRecall];
  int32_t seen[kMaxRecall];
  int32_t id[kMaxRecall];
  uint32_t uid[kMaxRecall];
};

struct ScanContext {
  int32_t count = 0;
  uint32_t scan_index = 0;  ///< 1-based count of updates since init/reset
  float range_m[kMaxObservations];
  float bearing_rad[kMaxObservations];
  float cx_m[kMaxObservations];  ///< observation in the scanner frame, Cartesian
  float cy_m[kMaxObservations];
  float ux[kMaxObservations];  ///< unit vector of the observation in S (cos, sin of the bearing)
  float uy[kMaxObservations];
  int32_t known_id[kMaxObservations];
  RecallList recall;
  // FastSLAM 2.0: the motion prior's covariance since the last update in the robot frame
  // (MotionCovariance, packed xx xy xt yy yt tt) and the key of the pose draws.
  float motion_cov[6];
  uint64_t rng_seed;
  uint64_t rng_step;
};

/// Constants of the measurement step, flattened from FilterConfig (passed by value to kernels).
struct UpdateParams {
  // Scanner mount: origin in R and the cosine and sine of its yaw.
  float mount_x_m;
  float mount_y_m;
  float mount_cos;
  float mount_sin;
  float sigma_range_m;
  float sigma_range_rel;  ///< range sd per metre of observed range (observation_range_var)
  float sigma_bearing_rad;
  float min_range_m;
  float max_range_m;
  float half_fov_rad;        ///< fov/2: predictions outside are not "simulated" (thesis)
  float cos_half_fov_exact;  ///< cos(fov/2), -1 for a full circle
  float cos_half_fov;        ///< cos(fov/2 - margin) for the "expected in view" test
  float view_margin_m;       ///< landmarks this close to the range limit are not missed
  // fastslam1
  float gate_d2;
  float new_d2;
  float same_pole2;  ///< same_pole_m squared
  float new_log_lik;
  float unmatched_log_lik;
  float new_margin;  ///< FastSlamParams::new_landmark_margin (0: the constants)
  int32_t confirm_seen;
  int32_t tentative_max_misses;
  int32_t confirmed_max_misses;
  MapFullPolicy map_full;
  /// Non-zero: fastslam1 fills ParticleUpdateStats' pose-corrected residuals (what the noise
  /// adaptation reads). Zero when it is off: the accumulation was a third of the update's cost.
  int32_t residual_stats;
  // thesis
  float thesis_gate_m;
  float thesis_sigma_bearing_rad;
  float thesis_sigma_range_m;
  int32_t thesis_prune_min_seen;
  int32_t thesis_prune_after;
  float thesis_log_norm;  ///< log(sigma_a sqrt(2 pi)) + log(sigma_r sqrt(2 pi))
};

/// Per-particle counters of one update (summed by the host in particle order).
struct ParticleUpdateStats {
  uint16_t map_full_drops;
  uint16_t map_full_evictions;
  uint16_t recalled;  ///< site landmarks restored into the particle's map
  /// Observations matched to the particle's landmarks when there were at least 3 (fastslam
  /// modes), else 0; then the sums over them of (range, bearing) residual^2 / S after the
  /// least-squares correction of the particle's pose (pose_info_residuals): 2 * matches - 3
  /// degrees of freedom between the two.
  uint16_t matches;
  float innov_range2;
  float innov_bearing2;
};

}  // namespace poleslam::estimator
