// platform/mrclam/start_pose.hpp: the start pose of a robot that has no ground truth, from its
// first landmark sightings, so that its SLAM map can be scored in the landmark truth's frame.
//
// SLAM fixes its frame by the start pose. Robot 1 has ground truth and starts at its true pose;
// robots 2-5 of Dataset 1 have none here. This fit uses what the scorer is given anyway (the
// landmark truth) and the identities of the first `window_s` seconds of detections: the commanded
// twist is dead-reckoned from an unknown start pose S, every detection becomes a point in S's
// frame, and S is the rigid transform that puts those points on their landmarks in least
// squares (eval::align_rigid), refitted once without the detections more than 3 median
// residuals away. The filter itself still runs without identities. docs/mrclam.md gives the
// fit's error where the truth is known (robots 1 and 2).
#pragma once

#include <cstdint>
#include <string>

#include "estimator/types.hpp"
#include "mrclam/dataset.hpp"

namespace poleslam::mrclam {

struct StartPoseFit {
  estimator::Pose2 pose;      ///< robot pose at t = 0 in the landmark frame
  double window_s = 0.0;      ///< detections used: t in [0, window_s]
  int32_t detections = 0;     ///< detections in the final fit
  int32_t landmarks = 0;      ///< distinct landmarks among them
  int32_t rejected = 0;       ///< detections left out of the final fit
  double rms_residual_m = 0;  ///< RMS distance of the fitted points to their landmarks
};

/// Fits the start pose of options.robot (identities are taken from the barcodes whatever
/// options.known_ids says; any ground truth is ignored). @return false with *error when the
/// window holds fewer than two distinct landmarks or the files fail.
bool fit_start_pose(const DatasetOptions& options, double window_s, StartPoseFit* out,
                    std::string* error);

}  // namespace poleslam::mrclam
