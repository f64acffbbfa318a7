// emulators/scan_source.hpp: where emulated scanners get their scans.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "hal/scan_frame.hpp"
#include "units/angle.hpp"

namespace poleslam::emulators {

/// Produces one scan per call, in the scanner frame (x forward, CCW+), flags per beam
/// (kBeamValid, kBeamReflective, kBeamOverRange, kBeamDazzled, kBeamInvalid) and optionally
/// rssi[]. Called from the emulator's thread only.
class ScanSource {
 public:
  virtual ~ScanSource() = default;
  /// @return false when the source is exhausted (the emulator then repeats nothing and stays
  ///         silent, like a scanner whose motor stopped).
  virtual bool next_scan(hal::ScanFrame* out) = 0;
};

/// A fixed synthetic world: a round room with poles (reflective cylinders) around the scanner.
/// Deterministic; used when no simulator is plugged in.
class SyntheticScanSource final : public ScanSource {
 public:
  struct Pole {
    double x_m, y_m, radius_m;
  };
  struct Config {
    uint16_t beam_count = 361;
    float start_angle_rad = -units::kHalfPiF;   ///< beam 0 (LMS2xx: the right, -90 deg)
    float step_rad = 0.5f * units::kDegToRadF;  ///< 0.5 deg
    double wall_radius_m = 6.0;                 ///< everything else is a wall this far away
    std::vector<Pole> poles = {{2.0, 0.5, 0.05}, {3.0, -1.5, 0.05}, {1.5, 2.5, 0.05}};
    uint16_t rssi_wall = 300;
    uint16_t rssi_pole = 4000;
    int32_t over_range_beam = 10;  ///< this beam reports no echo (-1: none)
  };
  explicit SyntheticScanSource(Config cfg) : cfg_(std::move(cfg)) {}
  SyntheticScanSource() : SyntheticScanSource(Config{}) {}
  bool next_scan(hal::ScanFrame* out) override;
  const Config& config() const { return cfg_; }

 private:
  Config cfg_;
  uint32_t n_ = 0;
};

}  // namespace poleslam::emulators
