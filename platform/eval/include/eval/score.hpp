// platform/eval/score.hpp: accuracy of an estimated trajectory and map against ground truth.
//
// Definitions (docs/scoring.md):
//  - pose RMSE: sqrt(mean |p_est - p_true|^2) over paired poses (position only, metres);
//  - aligned: the same after the rigid SE(2) transform (rotation + translation, no scale) that
//    minimises the sum of squared position errors (closed form, Horn/Umeyama in 2D);
//  - heading RMSE: sqrt(mean wrap(theta_est - theta_true)^2), the aligned variant adds the
//    alignment's rotation to every estimated heading;
//  - map RMSE: for each TRUE landmark, its distance to the nearest estimated landmark (after the
//    trajectory's alignment when requested); sqrt of the mean of their squares;
//  - found: true landmarks with an estimate within match_radius, one-to-one (greedy by distance);
//    spurious: estimates matched to no true landmark.
// Host tooling: plain values, no state; safe from any thread.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "estimator/filter.hpp"
#include "estimator/types.hpp"

namespace poleslam::eval {

struct Point2 {
  double x_m = 0.0;
  double y_m = 0.0;
};

struct TimedPose {
  uint64_t stamp_us = 0;
  double x_m = 0.0;
  double y_m = 0.0;
  double theta_rad = 0.0;
};

/// p' = R(theta) p + t.
struct Rigid2 {
  double theta_rad = 0.0;
  double tx_m = 0.0;
  double ty_m = 0.0;
  Point2 apply(Point2 p) const;
  TimedPose apply(const TimedPose& p) const;  ///< also rotates the heading
};

/// The rigid transform that maps `from` onto `to` in least squares (pairs by index; sizes must
/// match). Fewer than 2 points: translation only (or identity when empty).
Rigid2 align_rigid(const std::vector<Point2>& from, const std::vector<Point2>& to);

/// Truth linearly interpolated at each estimate's stamp (heading interpolated on the shortest
/// arc). Estimates outside the truth's time span get the nearest end pose when within
/// max_extrapolation_us, otherwise they are skipped. Returns pairs (estimate, truth).
struct PosePair {
  TimedPose est;
  TimedPose truth;
};
std::vector<PosePair> pair_by_time(const std::vector<TimedPose>& truth,
                                   const std::vector<TimedPose>& estimate,
                                   uint64_t max_extrapolation_us = 100000);

struct TrajectoryScore {
  int64_t count = 0;
  double pose_rmse_m = 0.0;
  double pose_rmse_aligned_m = 0.0;
  double heading_rmse_rad = 0.0;
  double heading_rmse_aligned_rad = 0.0;
  double max_error_m = 0.0;    ///< largest raw position error
  double final_error_m = 0.0;  ///< raw position error of the last pair
  Rigid2 alignment;            ///< maps estimates onto truth
};
/// count == 0 gives all zeros (callers should report "no pairs").
TrajectoryScore score_trajectory(const std::vector<PosePair>& pairs);

struct EstLandmark {
  double x_m = 0.0;
  double y_m = 0.0;
  double cov_xx = 0.0, cov_xy = 0.0, cov_yy = 0.0;  ///< m^2; all zero = no covariance known
  int32_t id = -1;
};
struct TrueLandmark {
  int32_t id = 0;
  double x_m = 0.0;
  double y_m = 0.0;
};

struct MapScore {
  int32_t landmarks_true = 0;
  int32_t landmarks_estimated = 0;
  int32_t landmarks_found = 0;
  int32_t landmarks_spurious = 0;
  /// NaN when there are no estimates at all (no nearest estimate exists) or no true landmarks.
  double map_rmse_m = 0.0;
  /// RMSE over found (matched) landmarks only, to the matched estimate; NaN if none found.
  double matched_rmse_m = 0.0;
  /// For each true landmark (input order), the index of its matched estimate or -1.
  std::vector<int32_t> match;
};
/// `alignment` (may be null = identity) is applied to the estimates first.
MapScore score_map(const std::vector<TrueLandmark>& truth, const std::vector<EstLandmark>& est,
                   const Rigid2* alignment, double match_radius_m = 0.3);

/// The true landmarks that were inside the scanner's field (min/max range, field of view; no
/// occlusion) from the TRUE scanner pose of at least one scored pose (`pairs`, the mount from
/// `sensor`): the ones the run could have mapped. *never_in_view (may be null) counts the rest.
/// A map score over a landmark the sensor never had in view measures the world, not the
/// filter. Empty `pairs` (nothing scored): every landmark is kept.
std::vector<TrueLandmark> landmarks_in_view(const std::vector<TrueLandmark>& truth,
                                            const std::vector<PosePair>& pairs,
                                            const estimator::SensorModel& sensor,
                                            int32_t* never_in_view);

/// The rigid transform that puts an estimated map on the true landmarks, for runs whose frame no
/// trajectory truth fixes (a robot without pose truth): from `initial`, alternately match
/// (score_map's one-to-one matching within max_match_m) and refit to the matched pairs
/// (align_rigid), until the matches repeat (at most 20 rounds). Fewer than two matches: returns
/// `initial`. Three degrees of freedom against the whole map; spurious estimates beyond
/// max_match_m do not pull it. Scores after it measure the map's shape, not its frame.
Rigid2 register_map(const std::vector<TrueLandmark>& truth, const std::vector<EstLandmark>& est,
                    const Rigid2& initial, double max_match_m = 1.0);

/// The first landmark_count entries of an estimator answer.
std::vector<EstLandmark> landmarks_from(const estimator::Estimate& e);

/// The map a run reports: the filter's site map (every confirmed pole) when it keeps one, else
/// the most likely particle's map (landmarks_from). What `sim`, `replay` and `eval` score.
std::vector<EstLandmark> reported_map(const estimator::Filter& filter);

}  // namespace poleslam::eval
