// sick_lidar/counters.hpp: device counters as 64-bit monotonic values.
#pragma once

#include <cstdint>

namespace poleslam::drivers::sick {

/// Unwraps the 32-bit device microsecond clock (wraps every 2^32 us = 71.58 min) into 64 bits.
/// A forward step of less than 2^31 us (35.8 min) is a normal advance, across a wrap or not;
/// a larger one is read as the device restarting (reset_count() increments) and the unwrapped
/// time continues from the last value so it never goes backwards.
class DeviceClockUnwrapper {
 public:
  uint64_t unwrap(uint32_t raw) {
    if (!have_) {
      have_ = true;
      last_raw_ = raw;
      last_ = raw;
      return last_;
    }
    const uint32_t delta = raw - last_raw_;  // modulo 2^32
    if (delta < 0x80000000u) {
      if (raw < last_raw_) ++wraps_;
      last_ += delta;
    } else {
      ++resets_;
      last_ += 1;
    }
    last_raw_ = raw;
    return last_;
  }
  uint64_t wraps() const { return wraps_; }
  uint64_t reset_count() const { return resets_; }

 private:
  bool have_ = false;
  uint32_t last_raw_ = 0;
  uint64_t last_ = 0;
  uint64_t wraps_ = 0;
  uint64_t resets_ = 0;
};

/// Counts scans missing between consecutive device scan counters of `bits` width (16 for
/// LMDscandata). A step of 1 is normal; a step of k > 1 means k - 1 scans were lost; a step of
/// 0 or a backwards step (more than half the range) is a device restart: no loss counted.
class ScanGapDetector {
 public:
  explicit ScanGapDetector(unsigned bits = 16)
      : mask_(bits >= 32 ? 0xFFFFFFFFu : ((1u << bits) - 1)) {}
  /// @return scans missed before `counter`.
  uint32_t update(uint32_t counter) {
    counter &= mask_;
    if (!have_) {
      have_ = true;
      last_ = counter;
      return 0;
    }
    const uint32_t step = (counter - last_) & mask_;
    last_ = counter;
    if (step == 0 || step > (mask_ >> 1)) {
      ++resets_;
      return 0;
    }
    dropped_ += step - 1;
    return step - 1;
  }
  uint64_t dropped() const { return dropped_; }
  uint64_t reset_count() const { return resets_; }

 private:
  uint32_t mask_;
  bool have_ = false;
  uint32_t last_ = 0;
  uint64_t dropped_ = 0;
  uint64_t resets_ = 0;
};

}  // namespace poleslam::drivers::sick
