#include "platform/posix_clock.hpp"

#include <time.h>

namespace poleslam::platform {

uint64_t PosixClock::now_us() const {
  timespec ts{};
  // CLOCK_MONOTONIC cannot fail with a valid pointer; if it ever does, 0 is a visible anomaly.
  if (::clock_gettime(CLOCK_MONOTONIC, &ts) != 0) return 0;
  return static_cast<uint64_t>(ts.tv_sec) * 1000000u + static_cast<uint64_t>(ts.tv_nsec) / 1000u;
}

}  // namespace poleslam::platform
