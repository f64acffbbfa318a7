// hal/wheel_encoder.hpp: the device class that yields wheel rotation increments.
#pragma once

#include <cstdint>

#include "hal/status.hpp"

namespace poleslam::hal {

/// Rotation of both wheels since the previous sample, in radians at the wheel
/// (after gear ratio), positive when the wheel drives the robot forwards.
struct WheelIncrement {
  /// Host monotonic time the rotation ends at: the newer of the two wheel samples, or, when
  /// the drives latch their positions on a SYNC, the SYNC's receive stamp.
  uint64_t stamp_us = 0;
  double left_rad = 0.0;
  double right_rad = 0.0;
  double dt_s = 0.0;  ///< time covered by this increment (device or host time)
};

/// Wheel encoder pair. poll() is called from one thread.
class WheelEncoder {
 public:
  virtual ~WheelEncoder() = default;
  /// Waits at most `timeout_us` for the next increment.
  /// @return kOk with *out filled; kTimeout; kStale when a wheel has gone silent (no
  ///         increment is invented); other Status on transport failure.
  virtual Status poll(WheelIncrement* out, uint32_t timeout_us) = 0;
};

}  // namespace poleslam::hal
