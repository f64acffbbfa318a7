#include "suite/world_source.hpp"

#include <algorithm>
#include <cstdint>

#include "estimator/reflector_extraction.hpp"
#include "pipeline/sim_setup.hpp"
#include "pipeline/slam_runner.hpp"

namespace poleslam::suite {

const char* simulator_name(SimulatorKind kind) {
  return kind == SimulatorKind::kBeam ? "beam" : "features";
}

bool parse_simulator(const std::string& text, SimulatorKind* kind) {
  if (text == "beam") {
    *kind = SimulatorKind::kBeam;
    return true;
  }
  if (text == "features") {
    *kind = SimulatorKind::kFeatures;
    return true;
  }
  return false;
}

struct WorldSource::Impl {
  SimulatorKind kind;
  sim::Simulator beam;
  sim::FeatureSimulator features;
  estimator::ReflectorConfig reflector;
  std::vector<uint8_t> reflective, valid;
  int64_t observations = 0;

  // Only the simulator of `kind` is driven; the other is built on an empty world (cheap, and
  // keeps both members plain values).
  Impl(SimulatorKind k, const sim::WorldConfig& w, uint64_t seed)
      : kind(k),
        beam(k == SimulatorKind::kBeam ? w : sim::WorldConfig{}, seed),
        features(k == SimulatorKind::kFeatures ? w : sim::WorldConfig{}, seed),
        reflector(pipeline::reflector_config_for_world(w)),
        reflective(hal::ScanFrame::kMaxBeams),
        valid(hal::ScanFrame::kMaxBeams) {}

  bool next_beam(SourceTick* out) {
    if (!beam.next(&out->tick)) return false;
    out->scan.count = 0;
    out->scan.stamp_us = out->tick.stamp_us;
    out->extracted = out->tick.has_scan;
    out->extraction = estimator::ReflectorStats{};
    out->dropped = 0;
    if (!out->tick.has_scan) return true;
    const estimator::RawScanView view =
        pipeline::view_of(beam.scan(), out->tick.stamp_us, reflective.data(), valid.data());
    // kCapacity still fills the scan (the dropped poles are in the stats); kInvalidArgument
    // cannot happen for the simulator's frames, and leaves an empty scan if it did.
    (void)estimator::extract_reflectors(view, reflector, &out->scan, &out->extraction);
    out->scan.stamp_us = out->tick.stamp_us;
    observations += out->scan.count;
    return true;
  }

  bool next_features(SourceTick* out) {
    if (!features.next(&out->tick)) return false;
    out->scan.count = 0;
    out->scan.stamp_us = out->tick.stamp_us;
    out->extracted = false;
    out->dropped = 0;
    if (!out->tick.has_scan) return true;
    const std::vector<sim::FeatureObservation>& obs = features.observations();
    const size_t n = std::min(obs.size(), static_cast<size_t>(estimator::kMaxObservations));
    for (size_t i = 0; i < n; ++i) {
      estimator::Observation& o = out->scan.obs[i];
      o.range_m = static_cast<float>(obs[i].range_m);
      o.bearing_rad = static_cast<float>(obs[i].bearing_rad);
      o.known_id = -1;
    }
    out->scan.count = static_cast<int32_t>(n);
    observations += static_cast<int64_t>(n);
    out->dropped = static_cast<int32_t>(obs.size() - n);
    return true;
  }
};

WorldSource::WorldSource(SimulatorKind kind, const sim::WorldConfig& world, uint64_t seed)
    : impl_(std::make_unique<Impl>(kind, world, seed)) {}
WorldSource::~WorldSource() = default;

bool WorldSource::next(SourceTick* out) {
  return impl_->kind == SimulatorKind::kBeam ? impl_->next_beam(out) : impl_->next_features(out);
}

SimulatorKind WorldSource::kind() const {
  return impl_->kind;
}

int64_t WorldSource::observations() const {
  return impl_->observations;
}

const sim::FeatureStats& WorldSource::feature_stats() const {
  return impl_->features.stats();
}

}  // namespace poleslam::suite
