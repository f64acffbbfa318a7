// hal/clock.hpp: the monotonic time source. Every received item is stamped with it.
#pragma once

#include <cstdint>

namespace poleslam::hal {

/// Monotonic clock in microseconds (CLOCK_MONOTONIC on Linux; simulated time in tests).
/// Thread-safe; never goes backwards; unrelated to wall-clock time.
class Clock {
 public:
  virtual ~Clock() = default;
  virtual uint64_t now_us() const = 0;
};

}  // namespace poleslam::hal
