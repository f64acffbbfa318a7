#include "emulators/byte_corruptor.hpp"

namespace poleslam::emulators {

namespace {
double clamp(double v, double lo, double hi) {
  if (!(v >= lo)) return lo;  // NaN too
  return v > hi ? hi : v;
}
}  // namespace

ByteCorruptor::ByteCorruptor(double fraction, double mean_burst_bytes, uint64_t seed)
    : fraction_(clamp(fraction, 0.0, 1.0)),
      mean_burst_(clamp(mean_burst_bytes, 1.0, 1e9)),
      // fraction 1: the bad state is entered at once and never left for long.
      p_enter_(fraction_ >= 1.0 ? 1.0 : fraction_ / (mean_burst_ * (1.0 - fraction_))),
      p_leave_(1.0 / mean_burst_),
      rng_(seed) {}

size_t ByteCorruptor::apply(uint8_t* p, size_t n) {
  if (fraction_ <= 0.0) {
    bytes_seen_ += n;
    return 0;
  }
  size_t hits = 0;
  const bool independent = mean_burst_ <= 1.0;
  for (size_t i = 0; i < n; ++i) {
    bool hit;
    if (independent) {
      hit = u_(rng_) < fraction_;
    } else {
      // The state of this byte, then the transition to the next one's.
      hit = bad_;
      bad_ = bad_ ? u_(rng_) >= p_leave_ : u_(rng_) < p_enter_;
    }
    if (hit) {
      p[i] = static_cast<uint8_t>(p[i] ^ flip_(rng_));
      ++hits;
      if (!last_hit_) ++bursts_;
    }
    last_hit_ = hit;
  }
  bytes_seen_ += n;
  bytes_corrupted_ += hits;
  return hits;
}

}  // namespace poleslam::emulators
