// platform/posix_clock.hpp: hal::Clock over CLOCK_MONOTONIC.
#pragma once

#include "hal/clock.hpp"

namespace poleslam::platform {

class PosixClock final : public hal::Clock {
 public:
  uint64_t now_us() const override;
};

}  // namespace poleslam::platform
