// hal/range_scanner.hpp: the device class "2D scanning range finder".
#pragma once

#include <cstdint>

#include "hal/scan_frame.hpp"
#include "hal/status.hpp"

namespace poleslam::hal {

/// Health counters every scanner driver keeps (the daemon logs and publishes them).
struct ScannerStats {
  uint64_t scans_ok = 0;
  uint64_t scans_dropped = 0;       ///< gaps in the device scan counter
  uint64_t telegrams_rejected = 0;  ///< checksum / decode failures
  uint64_t bytes_discarded = 0;     ///< framing garbage
  uint64_t reconnects = 0;
  uint64_t watchdog_trips = 0;  ///< device silent longer than the configured limit
};

/// Scanner. poll() is called from one thread; it never blocks longer than timeout_us.
class RangeScanner {
 public:
  virtual ~RangeScanner() = default;
  /// @return kOk with a complete scan in *out; kTimeout; kDisconnected while reconnecting;
  ///         kStale when the data watchdog tripped.
  virtual Status poll(ScanFrame* out, uint32_t timeout_us) = 0;
  virtual ScannerStats stats() const = 0;
};

}  // namespace poleslam::hal
