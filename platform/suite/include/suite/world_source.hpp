// platform/suite/world_source.hpp: one simulated run's inputs, from the beam simulator (ray
// cast + reflector extraction) or the feature simulator, as the filter and the text log take
// them: encoder increments, truth and scans, tick by tick (docs/eval.md).
//
// Host tooling (allocates). Threading: one WorldSource per thread.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "estimator/reflector_extraction.hpp"
#include "estimator/types.hpp"
#include "sim/feature_simulator.hpp"
#include "sim/simulator.hpp"

namespace poleslam::suite {

enum class SimulatorKind : uint8_t {
  kBeam = 0,      ///< platform/sim Simulator + estimator::extract_reflectors
  kFeatures = 1,  ///< platform/sim FeatureSimulator (observation level)
};

/// "beam" / "features".
const char* simulator_name(SimulatorKind kind);
/// @return false for anything but "beam" and "features".
bool parse_simulator(const std::string& text, SimulatorKind* kind);

struct SourceTick {
  sim::SimTick tick;
  /// tick.has_scan: the scan's observations in the scanner frame (range from the scanner
  /// origin, bearing from its x axis; the world's lidar.mount_* place it on the robot), stamped
  /// tick.stamp_us. At most kMaxObservations.
  estimator::Scan scan;
  /// Beam simulator: the scan came out of reflector extraction, with these counters (the poles
  /// it dropped for capacity are in extraction.dropped_capacity).
  bool extracted = false;
  estimator::ReflectorStats extraction;
  /// Feature simulator: observations of this scan beyond kMaxObservations, not in `scan`.
  int32_t dropped = 0;
};

class WorldSource {
 public:
  /// Copies the world; seeds the simulator with `seed`. A world that fails validate_world
  /// gives a source whose next() returns false at once.
  WorldSource(SimulatorKind kind, const sim::WorldConfig& world, uint64_t seed);
  ~WorldSource();
  WorldSource(const WorldSource&) = delete;
  WorldSource& operator=(const WorldSource&) = delete;

  /// The next control tick (and its scan). @return false at the end of the path.
  bool next(SourceTick* out);

  SimulatorKind kind() const;
  /// Observations passed on in scans so far.
  int64_t observations() const;
  /// What the feature simulator did so far (all zero for the beam simulator).
  const sim::FeatureStats& feature_stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace poleslam::suite
