// FakeClock: a hal::Clock whose time only moves when a test (or a fake device waiting on it)
// advances it, so device-facing code runs in simulated time and tests never sleep.
#pragma once

#include <atomic>
#include <cstdint>

#include "hal/clock.hpp"

namespace poleslam::test {

class FakeClock final : public hal::Clock {
 public:
  explicit FakeClock(uint64_t start_us = 1000000) : t_(start_us) {}
  uint64_t now_us() const override { return t_.load(); }
  void advance(uint64_t d_us) { t_.fetch_add(d_us); }
  /// Moves to `t_us` if that is later (a monotonic clock never goes back).
  void advance_to(uint64_t t_us) {
    uint64_t cur = t_.load();
    while (t_us > cur && !t_.compare_exchange_weak(cur, t_us)) {
    }
  }

 private:
  std::atomic<uint64_t> t_;  // atomic: a fake device thread may read it while a test advances it
};

}  // namespace poleslam::test
