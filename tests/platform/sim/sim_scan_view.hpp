// Test helper: a simulator scan as the RawScanView that reflector extraction takes.
#pragma once

#include <cstdint>
#include <vector>

#include "estimator/reflector_extraction.hpp"
#include "hal/scan_frame.hpp"
#include "sim/simulator.hpp"

namespace poleslam::test {

/// Owns the beam masks (sim::beam_masks) so the view stays valid until the next view_of().
struct SimScanView {
  std::vector<uint8_t> reflective = std::vector<uint8_t>(hal::ScanFrame::kMaxBeams);
  std::vector<uint8_t> valid = std::vector<uint8_t>(hal::ScanFrame::kMaxBeams);

  /// Borrows `f` (ranges, angles, host stamp) and this object's masks.
  estimator::RawScanView view_of(const hal::ScanFrame& f) {
    sim::beam_masks(f, reflective.data(), valid.data());
    estimator::RawScanView v;
    v.beam_count = f.beam_count;
    v.start_angle_rad = f.start_angle_rad;
    v.step_rad = f.step_rad;
    v.range_m = f.range_m;
    v.reflective = reflective.data();
    v.valid = valid.data();
    v.stamp_us = f.host_stamp_us;
    return v;
  }
};

}  // namespace poleslam::test
