// hal/yaw_rate_sensor.hpp: the device class that yields yaw-rate readings (a gyro about the
// robot's vertical axis).
#pragma once

#include <cstdint>

#include "hal/status.hpp"

namespace poleslam::hal {

/// One yaw-rate reading, in the robot frame seen from above.
struct YawRateSample {
  /// Host monotonic receive time of the frame that carried the reading (microseconds). Drivers
  /// emit strictly increasing stamps, as the runtime requires of its gyro input.
  uint64_t stamp_us = 0;
  /// Rotation rate about the robot's up axis, rad/s, counter-clockwise positive seen from above
  /// (mounting direction already applied). Always finite.
  double rate_radps = 0.0;
};

/// Yaw-rate sensor. poll() is called from one thread.
class YawRateSensor {
 public:
  virtual ~YawRateSensor() = default;
  /// Waits at most `timeout_us` for the next reading.
  /// @return kOk with *out filled; kTimeout; kStale when the sensor has gone silent (no reading
  ///         is invented); other Status on transport failure.
  virtual Status poll(YawRateSample* out, uint32_t timeout_us) = 0;
};

}  // namespace poleslam::hal
