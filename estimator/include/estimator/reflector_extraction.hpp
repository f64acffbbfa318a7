// estimator/reflector_extraction.hpp: raw scan beams -> pole observations in the robot frame.
//
// The step the thesis ran before its filter: consecutive reflective beams form a cluster; a
// cluster whose chord width fits a pole becomes one observation of the pole's centre (the surface
// hit is moved back by the pole radius along the line of sight); the result is expressed in the
// robot frame using the scanner's mounting pose.
#pragma once

#include <cstdint>

#include "estimator/status.hpp"
#include "estimator/types.hpp"

namespace poleslam::estimator {

/// Borrowed view of one raw scan (no ownership, no copy). Beam i is at
/// start_angle_rad + i * step_rad in the scanner frame (x forward, CCW+).
struct RawScanView {
  int32_t beam_count = 0;
  float start_angle_rad = 0.0f;
  float step_rad = 0.0f;
  const float* range_m = nullptr;      ///< beam_count entries
  const uint8_t* reflective = nullptr; ///< nonzero = reflective beam (LMS2xx bit or RSSI test)
  const uint8_t* valid = nullptr;      ///< optional: nonzero = range is a measurement (nullptr = all)
  uint64_t stamp_us = 0;
};

struct ReflectorConfig {
  float pole_radius_m = 0.025f;      ///< 5 cm diameter poles
  float mount_x_m = 0.0f;            ///< scanner origin in the robot frame
  float mount_y_m = 0.0f;
  float mount_yaw_rad = 0.0f;        ///< scanner x axis relative to robot x axis
  float max_range_gap_m = 0.15f;     ///< neighbouring beams farther apart split a cluster
  int32_t max_gap_beams = 1;         ///< non-reflective beams tolerated inside a cluster
  float width_tolerance_m = 0.06f;   ///< accepted |measured chord - expected chord|
  int32_t min_beams = 1;
  float min_range_m = 0.05f;
  float max_range_m = 8.0f;
};

struct ReflectorStats {
  int32_t clusters = 0;
  int32_t rejected_width = 0;   ///< cluster too wide or narrow for a pole
  int32_t rejected_range = 0;
  int32_t dropped_capacity = 0; ///< more poles than kMaxObservations
};

/// Extracts pole observations. Pure, allocation-free, callable from any thread.
/// @return kOk; kInvalidArgument for a malformed view (null arrays, count < 0, NaN angles);
///         kCapacity when poles were dropped (out still holds kMaxObservations of them).
Status extract_reflectors(const RawScanView& scan, const ReflectorConfig& config, Scan* out,
                          ReflectorStats* stats);

}  // namespace poleslam::estimator
