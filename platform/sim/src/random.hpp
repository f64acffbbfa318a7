// Counter-based draws for the simulator: Philox4x32-10 keyed by the seed, counter = (stream,
// tick, index). Each draw is a pure function of its coordinates, so adding a beam or a noise
// source never shifts other draws, and no std:: distribution (implementation-defined) is used.
#pragma once

#include <Random123/philox.h>

#include <cmath>
#include <cstdint>

#include "units/angle.hpp"

namespace poleslam::sim::detail {

enum Stream : uint32_t {
  kStreamSlip = 1,
  kStreamRange = 2,
  kStreamFalseReflective = 3,
  kStreamDropout = 4,
  kStreamGyro = 5,  ///< gyro white noise (index 0) and bias walk (index 1)
  // The feature simulator (feature_simulator.cpp): its own streams, so that one seed does not
  // give it the beam simulator's slip draws.
  kStreamFeatureSlip = 16,
  kStreamFeatureMiss = 17,
  kStreamFeatureRange = 18,
  kStreamFeatureBearing = 19,
  kStreamFeatureClutter = 20,
  kStreamFeatureGyro = 21,
};

class CounterRng {
 public:
  explicit CounterRng(uint64_t seed) {
    key_[0] = static_cast<uint32_t>(seed);
    key_[1] = static_cast<uint32_t>(seed >> 32);
  }

  /// Four raw 32-bit words for (stream, tick, index).
  r123::Philox4x32::ctr_type raw(uint32_t stream, uint64_t tick, uint32_t index) const {
    r123::Philox4x32::ctr_type c = {
        {stream, static_cast<uint32_t>(tick), static_cast<uint32_t>(tick >> 32), index}};
    return gen_(c, key_);
  }

  /// Uniform in the open interval (0, 1) from 32 bits.
  static double to_open01(uint32_t bits) { return (static_cast<double>(bits) + 0.5) * 0x1p-32; }

  double uniform(uint32_t stream, uint64_t tick, uint32_t index) const {
    return to_open01(raw(stream, tick, index).v[0]);
  }

  /// Standard normal by Box-Muller from words 0 and 1 (word 2/3 unused).
  double normal(uint32_t stream, uint64_t tick, uint32_t index) const {
    const auto r = raw(stream, tick, index);
    const double u1 = to_open01(r.v[0]);
    const double u2 = to_open01(r.v[1]);
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(units::kTwoPi * u2);
  }

 private:
  r123::Philox4x32 gen_;
  r123::Philox4x32::key_type key_ = {{0, 0}};
};

}  // namespace poleslam::sim::detail
