// estimator/reflector_extraction.hpp: raw scan beams -> pole observations in the scanner frame.
//
// The step the thesis ran before its filter: consecutive reflective beams form a cluster; a
// cluster whose chord width fits a pole becomes one observation of the pole's centre (the surface
// hit is moved back by the pole radius along the line of sight). Observations stay in the scanner
// frame (range from the scanner origin, bearing from its x axis): the filter applies the mount
// (SensorModel::mount_*), so that it can judge visibility where the scanner is.
//
// Per cluster (beams first..last, n reflective beams, D = estimated centre distance):
//  - bearing (scanner frame) = midpoint of the first and last beam angles: the pole's edges lie
//    within one step outside them, so the error is below step/2 for any pole position;
//  - each hit r_i at offset d_i from that bearing gives D_i = r_i cos d_i + sqrt(R^2 - (r_i sin
//    d_i)^2) (the far root: the beam hit the near face); D = mean of D_i;
//  - too wide:   (last - first) * |step| * D > 2R + width_tolerance_m   (walls, strips, people
//                with reflective vests);
//  - too narrow: (last - first + 2) * |step| * D < 2R - narrow_tolerance_m  (a pole that close
//                must light more beams: isolated false returns at short range);
//  - a cluster that touches the first or last beam of the scan may be cut by the field of view
//    (its bearing would be biased): rejected, counted in rejected_edge;
//  - a pole stands in front of what lies beside it: the nearest beam with a measured range on
//    each side of the cluster (within standout_search_beams) must be at least min_standout_m
//    beyond the cluster's nearest hit, else rejected_flush. A reflective patch of a surface is
//    flush with its neighbours (a false return on a wall) or has a nearer neighbour on one side
//    (a strip or wall seen edge-on, whose beams step away in range and split into one-beam
//    clusters that are as narrow as a distant pole); so has a pole cut by a nearer object (its
//    bearing would be biased). A side without a measured beam (nothing within range, dropouts)
//    passes;
//  - D outside [min_range_m, max_range_m]: rejected_range.
// Beams with a non-finite range, or with range <= 0, never belong to a cluster (counted in
// invalid_beams). Observations come out in beam order.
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
  const float* range_m = nullptr;       ///< beam_count entries
  const uint8_t* reflective = nullptr;  ///< nonzero = reflective beam (LMS2xx bit or RSSI test)
  const uint8_t* valid = nullptr;  ///< optional: nonzero = range is a measurement (nullptr = all)
  uint64_t stamp_us = 0;
};

struct ReflectorConfig {
  float pole_radius_m = 0.025f;      ///< 5 cm diameter poles
  float max_range_gap_m = 0.15f;     ///< neighbouring beams farther apart split a cluster
  int32_t max_gap_beams = 1;         ///< non-reflective beams tolerated inside a cluster
  float width_tolerance_m = 0.06f;   ///< clusters wider than 2R by more than this are rejected
  float narrow_tolerance_m = 0.02f;  ///< clusters narrower than 2R by more than this are rejected
  int32_t min_beams = 1;
  /// The nearest measured neighbour beam on each side must lie this much beyond the cluster's
  /// nearest hit (above). A pole against a wall has its neighbours about 1-2 radii beyond its
  /// front, so keep this below the pole radius minus the range noise for such sites.
  float min_standout_m = 0.0f;
  /// Beams searched on each side for a measured neighbour (0: the standout test is off).
  int32_t standout_search_beams = 2;
  float min_range_m = 0.05f;
  float max_range_m = 8.0f;
};

struct ReflectorStats {
  int32_t clusters = 0;
  int32_t rejected_width = 0;  ///< cluster too wide for a pole
  int32_t rejected_range = 0;
  int32_t dropped_capacity = 0;  ///< more poles than kMaxObservations
  int32_t rejected_narrow = 0;   ///< cluster too narrow for a pole at its range
  int32_t rejected_edge = 0;     ///< cluster touches the first/last beam (cut by the field)
  int32_t invalid_beams = 0;     ///< reflective beams with NaN/Inf/<= 0 range (ignored)
  int32_t rejected_flush = 0;    ///< a neighbour beam not beyond the cluster (not a free pole)
  int32_t accepted = 0;          ///< observations produced (including dropped ones)
};

/// Extracts pole observations. Pure, allocation-free, callable from any thread. `stats` may be
/// null; when given it is reset first.
/// @return kOk; kInvalidArgument for a malformed view (null arrays, count < 0, NaN angles or a
///         zero step) or config (radius <= 0, NaN field), with out->count = 0;
///         kCapacity when poles were dropped (out still holds kMaxObservations of them).
Status extract_reflectors(const RawScanView& scan, const ReflectorConfig& config, Scan* out,
                          ReflectorStats* stats);

}  // namespace poleslam::estimator
