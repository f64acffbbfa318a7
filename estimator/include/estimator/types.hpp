// estimator/types.hpp: the estimator's input and output language.
//
// Units: metres, radians, seconds; timestamps in microseconds of the caller's monotonic clock.
// Frames: world (map) frame W; robot frame R with x forward, y left, origin at the centre of the
// drive axle, theta counter-clockwise from W's x axis; scanner frame S, mounted at
// SensorModel::mount_* in R. Observations are in S (range from the scanner origin, bearing from
// its x axis): the filter applies the mount, so visibility is judged where the scanner is.
#pragma once

#include <cstdint>

#include "estimator/capacity.hpp"

namespace poleslam::estimator {

/// Planar pose of R in W.
struct Pose2 {
  float x_m = 0.0f;
  float y_m = 0.0f;
  float theta_rad = 0.0f;  ///< wrapped to (-pi, pi]
};

/// Wheel rotation increments since the previous input (encoders, after the gear ratio).
struct WheelInput {
  uint64_t stamp_us = 0;
  float left_rad = 0.0f;  ///< positive = wheel drives the robot forward
  float right_rad = 0.0f;
};

/// Body twist held constant over dt (datasets that log velocities instead of encoders).
struct TwistInput {
  uint64_t stamp_us = 0;
  float v_mps = 0.0f;
  float omega_radps = 0.0f;
  float dt_s = 0.0f;  ///< > 0
};

/// One pole seen by the scanner.
struct Observation {
  float range_m = 0.0f;      ///< > 0, from the scanner origin (S)
  float bearing_rad = 0.0f;  ///< from S's x axis, CCW positive
  int32_t known_id = -1;     ///< landmark id when the data set provides one, else -1
};

/// All poles of one scan (one instant). Fixed capacity; `count` <= kMaxObservations.
struct Scan {
  uint64_t stamp_us = 0;
  int32_t count = 0;
  Observation obs[kMaxObservations];
};

/// One landmark of the reported map (the most likely particle's map).
struct MapLandmark {
  float x_m = 0.0f;
  float y_m = 0.0f;
  float cov_xx = 0.0f, cov_xy = 0.0f, cov_yy = 0.0f;  ///< m^2 (fastslam1); 0 in thesis mode
  int32_t seen_count = 0;
  int32_t id = -1;   ///< known id if the data set gave one, else -1
  uint32_t uid = 0;  ///< the landmark's identity inside the filter (Particle::uid)
};

/// The filter's answer after a step.
struct Estimate {
  uint64_t stamp_us = 0;
  Pose2 pose;              ///< weighted mean (circular mean for theta)
  double cov[3][3] = {};   ///< weighted particle covariance of (x, y, theta) [m^2, m rad, rad^2]
  double neff = 0.0;       ///< effective sample size before any resampling of this step
  bool resampled = false;  ///< this step resampled
  int32_t best_particle = 0;
  /// Factors by which the filter currently raises the configured range and bearing sigmas
  /// (noise_adapt.hpp; 1 = as configured). Well above 1: the configuration understates the noise.
  float noise_scale_range = 1.0f;
  float noise_scale_bearing = 1.0f;
  /// Factors the inputs' distance and rotation are multiplied by (odometry_calibration.hpp; 1 =
  /// as measured): the odometry's scale errors as the filter has learnt them.
  float odometry_distance_scale = 1.0f;
  float odometry_turn_scale = 1.0f;
  int32_t landmark_count = 0;      ///< landmarks in the best particle's map
  MapLandmark map[kMaxLandmarks];  ///< first landmark_count entries valid
};

}  // namespace poleslam::estimator
