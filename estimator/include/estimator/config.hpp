// estimator/config.hpp: every tunable of the filter, in SI units, with validation.
//
// Defaults are the lab robot of the thesis (RobuLAB80: wheel radius 0.10 m, track 0.53 m,
// SICK LMS2xx: 180 deg field, 8 m) so `FilterConfig{}` is a usable starting point.
#pragma once

#include <cstdint>

#include "estimator/status.hpp"
#include "estimator/types.hpp"
#include "units/angle.hpp"

namespace poleslam::estimator {

enum class Mode : uint8_t {
  kThesis = 0,     ///< the 2013 thesis algorithm, faithful to its text (docs/thesis_mode.md)
  kFastSlam1 = 1,  ///< FastSLAM 1.0 with per-landmark EKFs (docs/fastslam1.md)
  kFastSlam2 =
      2,  ///< FastSLAM 2.0: the pose drawn from motion and observations (docs/fastslam2.md)
};

/// What a particle does with a new landmark when all kMaxLandmarks slots are taken. Slots
/// touched this scan (matched or new) are never freed.
enum class MapFullPolicy : uint8_t {
  kDropObservation = 0,   ///< ignore the observation (counted in FilterStats::map_full_drops)
  kReplaceTentative = 1,  ///< evict the weakest tentative landmark; confirmed ones stay
  /// Evict the weakest tentative landmark, else the confirmed landmark seen longest ago among
  /// those out of the scanner's view: the particle keeps a local map of the poles around it, so a
  /// site with more poles than slots keeps working (a pole re-mapped on return starts afresh).
  kReplaceStale = 2,
};

struct RobotGeometry {
  float wheel_radius_m = 0.10f;
  float track_width_m = 0.53f;  ///< distance between the wheel contact points
  /// A commanded twist moves the robot this long after its stamp (the drive's lag; MRCLAM's
  /// robots: about 0.17 s, docs/mrclam.md). The runtime (platform/runtime) holds each twist
  /// until then; the filter itself never reads it. Wheel inputs measure motion: no delay.
  float twist_delay_s = 0.0f;
  /// The heading change comes from a yaw-rate sensor's `gyro` inputs, the distance from the
  /// odometry (wheels or twist). The runtime (platform/runtime) substitutes the gyro's turn over
  /// each motion interval and hands the filter a twist, so the twist_* noise settings apply
  /// (twist_w_abs_radps: the gyro's noise). An interval the gyro does not cover (before its
  /// first reading, reaching back into a gap, or gyro_timeout_s after the last reading) keeps
  /// the odometry's own turn and is counted (docs/log_format.md, "Gyro and the heading").
  bool gyro_turn = false;
  float gyro_timeout_s = 0.5f;  ///< a gyro silent this long is dead: the odometry's turn is used
  /// Standing still (the odometry reports no motion over its intervals) this long makes the
  /// gyro's mean rate over every such standstill so far (weighted by length) its bias, subtracted
  /// from then on (0: never). While the odometry reports no motion the turn is 0 whatever the
  /// gyro says.
  float gyro_bias_standstill_s = 1.0f;
};

struct MotionNoise {
  /// Wheel inputs: each wheel rotation increment phi gets N(0, sigma^2) added, with
  /// sigma^2 = wheel_rw_sigma^2 |phi| + (wheel_rel_sigma phi)^2 + wheel_abs_sigma_rad^2
  /// (motion_model.hpp, wheel_sigma). The random walk (rad per sqrt(rad) of wheel rotation) is slip
  /// new in every increment, the same spread per metre at any input rate; the proportional part is
  /// a calibration error (the thesis's model: 0.05); the floor is per input.
  float wheel_rw_sigma = 0.005f;
  float wheel_rel_sigma = 0.005f;
  float wheel_abs_sigma_rad = 0.0005f;
  /// Twist input: sigma of v is a_v * |v| + b_v, of omega is a_w * |omega| + b_w * |v|.
  float twist_v_rel = 0.05f;
  float twist_v_abs_mps = 0.01f;
  float twist_w_rel = 0.05f;
  float twist_w_per_v = 0.02f;  ///< rad/s of heading noise per m/s of speed
  float twist_w_abs_radps = 0.005f;
};

/// Online odometry calibration (odometry_calibration.hpp): the distance and rotation scale errors
/// of the inputs, learnt from the estimate and applied to the inputs.
struct OdometryCalibrationParams {
  bool enabled = true;
  float max_rel = 0.05f;  ///< the factors stay within 1 +- this
  float window_m = 2.0f;  ///< travel per comparison of estimate and odometry
  /// Relative sd of the scale errors before any travel; added to the proportional motion noise,
  /// shrinking with the travel (OdometryCalibrator::uncertainty_rel). 0 by default: on the suite
  /// (docs/eval.md) 0.02 helped the world with a 0.5 % radius error a little and widened the
  /// 60 m corridor's drift more.
  float prior_rel = 0.0f;
};

/// The scanner: where it sits on the robot and what it sees. Observations (types.hpp) are measured
/// from the scanner origin S, bearing from S's x axis; range limits and the field of view are the
/// scanner's own, so visibility ("expected in view", "out of range") is judged from S, not from
/// the robot centre.
struct SensorModel {
  /// Scanner origin in the robot frame R and its x axis relative to R's x axis. Zero: the
  /// observations are already relative to the robot centre (what logs without a mount mean).
  float mount_x_m = 0.0f;
  float mount_y_m = 0.0f;
  float mount_yaw_rad = 0.0f;
  /// Errors of extracted pole centres (not raw beams): measured on simulated LMS2xx scans
  /// (0.5 deg steps, 1 cm resolution) as 1.0 cm and 0.0019 rad r.m.s., inflated ~1.5x.
  float sigma_range_m = 0.015f;
  float sigma_bearing_rad = 0.003f;
  /// Range sd per metre of range, added to sigma_range_m: sd(r) = sigma_range_m +
  /// sigma_range_rel r (r the observed range). 0: a constant sd, right for a LIDAR; a camera
  /// that ranges from a target's apparent size is worse far away (docs/mrclam.md: 0.038 m +
  /// 2.3 % of the range).
  float sigma_range_rel = 0.0f;
  float max_range_m = 8.0f;  ///< from the scanner: landmarks beyond are not expected to be seen
  float min_range_m = 0.05f;
  float fov_rad = units::kPiF;  ///< full field of view, centred on the scanner's x axis
  /// Landmarks within this margin of the range limit or field edge are not "expected": a
  /// sighting there is not reliable enough to count a miss against the landmark.
  float view_margin_m = 0.5f;
  float view_margin_rad = 0.1f;
};

/// Thesis mode parameters (Appendix A constants converted to SI; see docs/thesis_mode.md).
struct ThesisParams {
  float association_gate_m = 1.0f;  ///< Euclidean distance for "same landmark" (100 cm)
  float weight_sigma_bearing_rad = 0.08f;
  float weight_sigma_range_m = 1.0f;
  int32_t prune_min_seen = 100;    ///< landmarks seen fewer times than this ...
  int32_t prune_after_steps = 50;  ///< ... and unseen this many scans are removed
};

/// FastSLAM 1.0 parameters.
struct FastSlamParams {
  float gate_mahalanobis2 = 9.21f;            ///< chi2(2) 99%: beyond this never associate
  float new_landmark_mahalanobis2 = 13.8f;    ///< chi2(2) 99.9%: beyond this start a landmark
  float new_landmark_log_likelihood = -8.0f;  ///< log weight factor charged for a new landmark
  float unmatched_log_likelihood = -8.0f;     ///< observation in the ambiguous band (gate..new)
  /// > 0: both of the above are instead the log likelihood a match would have at the
  /// new-landmark gate with the observation's own noise, less this margin (nats): the charge
  /// follows the sensor's precision. 0: the constants above.
  float new_landmark_margin = 0.0f;
  int32_t confirm_seen = 3;          ///< seen this often = confirmed landmark (reported, kept)
  int32_t tentative_max_misses = 3;  ///< tentative landmark expected but missed this often: removed
  int32_t confirmed_max_misses =
      50;  ///< confirmed landmark missed this many scans in a row: removed
  float resample_neff_ratio = 0.5f;  ///< resample when Neff < ratio * M
  /// Poles of the site are at least this far apart: an observation this close to a confirmed
  /// landmark is that landmark whatever the configured noise says (it may be matched), none is
  /// mapped this close to any landmark, and the site map takes estimates this close for one
  /// pole. 0: the Mahalanobis gates alone.
  float same_pole_m = 0.4f;
  /// Measurement-noise adaptation (noise_adapt.hpp): time constant in scans (0: off) and the
  /// largest factor the configured sigma_range_m / sigma_bearing_rad may be raised by.
  float noise_adapt_scans = 0.0f;
  float noise_adapt_max_scale = 4.0f;
};

/// The site map (site_map.hpp): every confirmed pole, beyond the slots of one particle.
struct SiteMapParams {
  int32_t capacity = 1024;  ///< poles it can hold (0: off, no recall)
  /// Archived poles within max_range_m + this of the scanner are offered to the particles.
  float recall_margin_m = 1.0f;
};

/// Localisation on a fixed, saved map (estimator::Localizer, docs/localisation.md). The SLAM
/// filters ignore these.
struct LocalisationParams {
  int32_t map_capacity = 4096;  ///< poles the shared map can hold (storage fixed at init)
  /// Log likelihood of an observation that matches no map pole (clutter, an unmapped pole): the
  /// floor of every observation's term, so one stray reflector never kills a particle. An
  /// observation farther than sqrt(-2 this) Mahalanobis from every pole gets the floor.
  float outlier_log_likelihood = -4.6f;
  /// Start mode: false tracks from initial_pose (spread by initial_sigma_*); true is global
  /// localisation: particles uniform over the map's bounding box plus global_margin_m, every
  /// heading.
  bool global_start = false;
  float global_margin_m = 1.0f;
  /// Converged: the cloud's sd in x and in y below converged_sigma_xy_m and in heading below
  /// converged_sigma_theta_rad.
  float converged_sigma_xy_m = 0.1f;
  float converged_sigma_theta_rad = 0.05f;
  /// While not converged, each observation's position sd is widened by the cloud's own spread
  /// (position sd + range x heading sd), capped at this: a coarse likelihood that a sparse cloud
  /// can climb, narrowing as the cloud does (0: never widened).
  float anneal_max_m = 0.3f;
  /// A global start that converged and then explains under half the observations for this many
  /// scans in a row starts global localisation again (0: never, the default: on the default
  /// world a correct track dips below half at fast turns for a few seconds, docs/localisation.md).
  /// A tracking start is never restarted: it reports converged = false.
  int32_t relocalise_after_scans = 0;
};

/// The track monitor (track_monitor.hpp): whether the estimate still explains what the scanner
/// sees. It watches, never steers: no setting here changes the estimate.
struct TrackMonitorParams {
  /// An observation is explained when it lies within this squared Mahalanobis distance of a
  /// confirmed landmark of the reported map, with the observation's noise, the landmark's
  /// covariance and the pose's covariance together (chi2(2) 99.9 %: 13.8).
  float gate_mahalanobis2 = 13.8f;
  /// Time constant, in observations, of the explained fraction's moving average.
  float window_observations = 30.0f;
  /// The track is degraded while that average is below this (0: never).
  float degraded_below = 0.5f;
};

struct FilterConfig {
  Mode mode = Mode::kFastSlam1;
  int32_t particles = 1000;
  uint64_t seed = 1;
  int32_t threads = 1;              ///< CPU worker threads (results identical for any count)
  Pose2 initial_pose{};             ///< the thesis started at (0, 0, pi/2)
  float initial_sigma_xy_m = 0.0f;  ///< spread of the initial particle cloud
  float initial_sigma_theta_rad = 0.0f;
  RobotGeometry geometry;
  MotionNoise motion;
  OdometryCalibrationParams odometry;
  SensorModel sensor;
  ThesisParams thesis;
  FastSlamParams fastslam;
  SiteMapParams site;
  LocalisationParams localisation;
  MapFullPolicy map_full = MapFullPolicy::kReplaceStale;
  TrackMonitorParams track;
};

/// Checks every setting against its range (the table in config_table.hpp) and the rules between
/// settings (max_range_m > min_range_m, ...). @return kOk or kInvalidArgument with *why naming
/// the offending setting (a static string; validate_settings() gives the range as well).
Status validate(const FilterConfig& config, const char** why);

}  // namespace poleslam::estimator
