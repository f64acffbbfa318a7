// platform/mrclam/stats.hpp: noise models measured from a MRCLAM robot with ground truth
// (`poleslam mrclam-stats DIR --robot N`; the method and the Dataset 1 figures are in
// docs/mrclam.md).
//
// Measurements: every landmark detection against the truth pose (interpolated at its stamp) and
// the landmark truth: range and bearing residuals, overall and by true range, with robust
// spreads (1.4826 MAD) and outliers (beyond 5 robust sd); the camera mount and a clock offset
// fitted to the residuals (checks of the adapter's assumption of a camera at the robot centre
// and of synchronous clocks); detection probability by range and by bearing.
//
// Motion: the commanded twist, held as the adapter and runner hold it, integrated from the
// truth pose over windows of several lengths and compared with the truth at the window's end:
// heading, along-track and lateral errors; the systematic part (gains of the commanded speed and
// turn rate, turn-rate bias) by least squares; the random part as rate-independent random-walk
// densities (heading variance per metre and per radian, along-track variance per metre) and as
// the filter's own twist noise (estimator/motion_model.hpp: sigma per input, held over its dt),
// fitted by maximum likelihood to the window errors at this data's input rate.
//
// Host tooling: reads the whole robot into memory (about 100k inputs), single-threaded.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "mrclam/dataset.hpp"

namespace poleslam::mrclam {

struct StatsOptions {
  std::vector<double> windows_s = {2.0, 5.0, 10.0, 20.0, 40.0};
  double range_bin_m = 1.0;
  double bearing_bin_rad = 0.1;
  double outlier_sd = 5.0;  ///< residuals beyond this many robust sd are outliers
  /// A landmark counts as "in view" for the detection probability within this |bearing| ...
  double view_half_angle_rad = 0.6;
  double view_max_range_m = 10.0;  ///< ... and range.
  /// Truth rows further apart than this do not bracket a stamp (no interpolation over holes;
  /// raise it for a coarse truth such as a 1 Hz track).
  double max_truth_gap_s = 0.25;
};

struct Spread {
  int64_t n = 0;
  double mean = 0.0;
  double sd = 0.0;  ///< plain standard deviation
  double median = 0.0;
  double robust_sd = 0.0;  ///< 1.4826 * median absolute deviation
};

struct ResidualBin {
  double lo = 0.0, hi = 0.0;  ///< true range [m) of the bin
  Spread range_m;             ///< inliers
  Spread bearing_rad;         ///< inliers
};

struct DetectionBin {
  double lo = 0.0, hi = 0.0;
  int64_t in_view = 0;   ///< (scan, landmark) pairs with the landmark in this bin
  int64_t detected = 0;  ///< of those, detected in that scan
};

struct MeasurementStats {
  int64_t detections = 0;  ///< landmark detections with a truth pose
  int64_t outliers = 0;
  Spread range_all_m, bearing_all_rad;  ///< every detection
  Spread range_m, bearing_rad;          ///< inliers
  std::vector<ResidualBin> by_range;
  /// Inlier range sd as a + b * range: least squares over bins with >= 30 detections.
  double range_sd_intercept_m = 0.0;
  double range_sd_per_m = 0.0;
  /// Camera pose on the robot fitted to the inliers (Gauss-Newton), and the residual spreads
  /// with it.
  double mount_x_m = 0.0, mount_y_m = 0.0, mount_yaw_rad = 0.0;
  double mount_range_sd_m = 0.0, mount_bearing_sd_rad = 0.0;
  /// Bearing residual regressed on the commanded turn rate: a measurement stamp late by tau
  /// shows as slope tau. Standard error beside it.
  double clock_offset_s = 0.0;
  double clock_offset_se_s = 0.0;
  std::vector<DetectionBin> detection_by_range;
  std::vector<DetectionBin> detection_by_bearing;  ///< |bearing|
  double max_range_m = 0.0;                        ///< largest detected range
  double max_abs_bearing_rad = 0.0;
};

struct DriftWindow {
  double window_s = 0.0;
  int64_t windows = 0;
  double mean_distance_m = 0.0;
  double mean_rotation_rad = 0.0;  ///< mean of the integral of |omega|
  double heading_rms_rad = 0.0;
  double heading_p95_rad = 0.0;  ///< 95th percentile of |heading error|
  double along_rms_m = 0.0;
  double lateral_rms_m = 0.0;
  double position_rms_m = 0.0;
  /// The filter's twist noise fitted by maximum likelihood to this window length's errors
  /// (heading: twist_w_rel, twist_w_per_v_rad_per_m, with twist_w_abs_radps fixed; along-track:
  /// twist_v_rel, with twist_v_abs_mps fixed).
  double twist_w_rel = 0.0;
  double twist_w_per_v_rad_per_m = 0.0;
  double twist_v_rel = 0.0;
  /// Mean normalised squared heading error under that fit (1 = consistent).
  double heading_nees = 0.0;
};

struct MotionStats {
  int64_t inputs = 0;
  double duration_s = 0.0;
  double distance_m = 0.0;
  double rotation_rad = 0.0;  ///< integral of |omega|
  double mean_dt_s = 0.0;
  /// sum(dt^2) / sum(dt): the input period that the held-per-input noise model effectively sees
  /// (variance per second = sigma^2 * this).
  double effective_dt_s = 0.0;
  /// Systematic part over windows of `systematic_window_s`: heading error = w_gain_error * signed
  /// rotation + w_bias_radps * time; along-track error = v_gain_error * distance.
  double systematic_window_s = 0.0;
  double w_gain_error = 0.0;
  double w_bias_radps = 0.0;
  double v_gain_error = 0.0;
  /// The drive's lag: the delay d (0 to 0.5 s, 10 ms steps) that minimises the r.m.s. of the
  /// truth's heading rate at t minus the commanded omega at t - d (rates on a 50 ms grid, central
  /// differences over +-50 ms, where the truth has no gap); the filter setting twist_delay_s.
  double command_lag_s = 0.0;
  double command_lag_rms_radps = 0.0;     ///< that r.m.s. at the lag ...
  double command_no_lag_rms_radps = 0.0;  ///< ... and without one
  /// Random walk densities over the same windows (least squares on squared errors; rate
  /// independent): heading variance per metre driven and per radian turned, along-track
  /// variance per metre.
  double heading_var_per_m = 0.0;
  double heading_var_per_rad = 0.0;
  double along_var_per_m = 0.0;
  std::vector<DriftWindow> windows;
  /// Fixed absolute terms of the fits (so a robot standing still does not drift).
  double twist_w_abs_radps = 0.0;
  double twist_v_abs_mps = 0.0;
};

struct DatasetReport {
  int32_t robot = 0;
  std::string groundtruth;
  DatasetStats adapter;
  MeasurementStats measurement;
  MotionStats motion;
};

/// Computes the report for options.robot (which must have ground truth). @return false with
/// *error.
bool compute_stats(const DatasetOptions& options, const StatsOptions& stats_options,
                   DatasetReport* out, std::string* error);

}  // namespace poleslam::mrclam
