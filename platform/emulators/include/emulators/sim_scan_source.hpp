// emulators/sim_scan_source.hpp: the foundation simulator's raw beams as a ScanSource.
// Header-only so that poleslam_emulators builds without the simulator; users link poleslam_sim.
#pragma once

#include "emulators/scan_source.hpp"
#include "sim/simulator.hpp"

namespace poleslam::emulators {

/// Steps the simulator until its next scan and hands that scan out. Not thread-safe (the
/// simulator belongs to the emulator thread while the emulator runs).
class SimScanSource final : public ScanSource {
 public:
  explicit SimScanSource(sim::Simulator& sim) : sim_(sim) {}
  bool next_scan(hal::ScanFrame* out) override {
    sim::SimTick tick;
    while (sim_.next(&tick)) {
      if (tick.has_scan) {
        *out = sim_.scan();
        return true;
      }
    }
    return false;
  }

 private:
  sim::Simulator& sim_;
};

}  // namespace poleslam::emulators
