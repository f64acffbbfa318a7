// platform/sim/feature_simulator.hpp: the second, independent simulator of the unseen-world
// suite (`poleslam featsim`, `poleslam eval`; docs/eval.md).
//
// It works at the level of observations: no beams are traced and no reflector extraction runs.
// A differential-drive robot follows the world's waypoints with its own controller (line
// tracking with a heading law, not the beam simulator's pure pursuit); wheel encoders see the
// commanded wheel rotation while the ground moves by it times the true radius times
// (1 + slip); at every scan each pole within the scanner's field of view and range is reported
// as (range, bearing) from the scanner origin with Gaussian noise, unless it is missed
// (per-pole probability) or hidden by a nearer pole or a wall; a Poisson number of false
// observations (clutter), uniform over the field of view and the range interval, is added.
// Settings: WorldConfig::robot, ::lidar (mount, field, range, scan period), ::features.
// Walkers and the beam-level lidar settings (step, resolution, false returns) are not used.
//
// Frames as in simulator.hpp. Observations are in the scanner frame S (range from its origin,
// bearing from its x axis, CCW).
// Determinism: every draw is Philox4x32-10 keyed by the seed with the counter (stream, tick or
// scan index, pole or wheel index), so one noise source never shifts another; no std::
// distribution is used. Threading: a plain value-owning object; one per thread.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "sim/simulator.hpp"

namespace poleslam::sim {

struct FeatureObservation {
  double range_m = 0.0;      ///< from the scanner origin, > 0
  double bearing_rad = 0.0;  ///< from the scanner's x axis, CCW positive
  int32_t pole_id = -1;      ///< the true pole (diagnostics only), -1 for clutter
};

/// Counts since construction (every pole in view ends up in exactly one of occluded, missed,
/// detected).
struct FeatureStats {
  int64_t scans = 0;
  int64_t poles_in_view = 0;  ///< within the field of view and [min_range, max_range]
  int64_t occluded = 0;       ///< in view but hidden by a nearer pole or a wall
  int64_t missed = 0;         ///< visible but not reported (features.miss_prob)
  int64_t detected = 0;       ///< reported with noise
  int64_t clutter = 0;        ///< false observations added
};

class FeatureSimulator {
 public:
  /// Copies the world. An invalid world (validate_world) gives a simulator whose next()
  /// returns false at once.
  FeatureSimulator(const WorldConfig& world, uint64_t seed);
  ~FeatureSimulator();
  FeatureSimulator(FeatureSimulator&&) noexcept;
  FeatureSimulator& operator=(FeatureSimulator&&) noexcept;
  FeatureSimulator(const FeatureSimulator&) = delete;
  FeatureSimulator& operator=(const FeatureSimulator&) = delete;

  /// Advances one control period (robot.control_period_s). Tick k is stamped k * period; a scan
  /// is taken at the end of every (scan_period / control_period)-th tick. The cumulative wheel
  /// angles are the encoder readings (quantised to encoder_counts_per_rev). @return false once
  /// the path's last lap is complete, for an invalid world, or on a moved-from simulator.
  bool next(SimTick* out);
  /// The latest scan's observations (the tick with has_scan), sorted by bearing (the sweep
  /// order of a scanner), clutter included. Valid until the next call of next().
  const std::vector<FeatureObservation>& observations() const;
  const FeatureStats& stats() const;
  const WorldConfig& world() const;
  /// Length of the waypoint polyline over all laps, metres.
  double path_length_m() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace poleslam::sim
