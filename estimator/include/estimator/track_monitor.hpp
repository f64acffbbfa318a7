// estimator/track_monitor.hpp: does the estimate still explain what the scanner sees?
//
// A particle filter that has lost its track does not stop: its particles keep a map, its pose
// keeps moving, Neff may look fine. What changes first is that the poles it sees no longer fall
// where the reported pose and map say they should: the best particle makes new landmarks where
// confirmed ones stand. The monitor checks every observation of every scan against the
// estimate the filter reports after the update (pose, pose covariance, the best particle's
// confirmed map): explained when its squared Mahalanobis distance to some confirmed landmark,
// with the observation noise, the landmark's covariance and the pose covariance together, is
// within TrackMonitorParams::gate_mahalanobis2.
//
// Only scans in which the estimate expects at least one confirmed landmark in view count (the
// filter's own visibility rule, sensor_expects): poles seen while exploring new ground are new,
// not a failure. A new pole is unexplained for the scans before it is confirmed (confirm_seen
// sightings), so the fraction is averaged over TrackMonitorParams::window_observations.
//
// It reads the Estimate only, so it works the same on every backend and mode (thesis mode has
// no landmark covariances: the gate uses the observation noise and the pose covariance).
// Fixed memory, no allocation; one thread drives a monitor.
#pragma once

#include <cstdint>

#include "estimator/config.hpp"
#include "estimator/scan_context.hpp"
#include "estimator/types.hpp"

namespace poleslam::estimator {

/// The monitor's state and counters (all counters monotonic since reset()).
struct TrackQuality {
  /// Moving average of the explained fraction over the counted scans' observations; NaN before
  /// the first counted observation (nothing to judge yet: not 0, not 1).
  double explained_ratio = 0.0;
  bool judged = false;          ///< explained_ratio has a value
  bool degraded = false;        ///< explained_ratio < degraded_below now
  uint64_t scans_counted = 0;   ///< scans with a confirmed landmark expected in view
  uint64_t scans_degraded = 0;  ///< of those, scans that ended degraded
  uint64_t episodes = 0;        ///< times the track went from healthy to degraded
  uint64_t observations_explained = 0;
  uint64_t observations_unexplained = 0;
  uint64_t first_degraded_us = 0;    ///< stamp of the first scan that ended degraded (if any)
  double min_explained_ratio = 1.0;  ///< the lowest average reached (1 until judged)
};

class TrackMonitor {
 public:
  TrackMonitor() { reset(); }
  explicit TrackMonitor(const FilterConfig& config) { configure(config); }

  /// Takes the sensor model, confirm rule and TrackMonitorParams of `config`, and resets.
  void configure(const FilterConfig& config);
  void reset();

  /// Judges `scan` against `estimate`, the filter's estimate after it took that scan.
  /// Observations the filter refuses (non-finite, outside the range limits) are not judged.
  void observe(const Scan& scan, const Estimate& estimate);

  const TrackQuality& quality() const { return q_; }

 private:
  UpdateParams u_{};
  TrackMonitorParams p_{};
  float sigma_range_m_ = 0.0f;
  float sigma_range_rel_ = 0.0f;
  float sigma_bearing_rad_ = 0.0f;
  TrackQuality q_{};
};

}  // namespace poleslam::estimator
