// emulators/byte_corruptor.hpp: line noise for a byte stream under test (the HIL fault proxy,
// the SICK framer tests), seeded and deterministic.
//
// Two models, both with a long-run fraction `fraction` of the bytes corrupted:
//   - independent (mean_burst_bytes == 1): each byte is hit with probability `fraction`, on
//     its own (white noise on a line);
//   - bursts (mean_burst_bytes > 1): a two-state Gilbert-Elliott channel, as an EMI spike or a
//     loose connector corrupts a run of consecutive bytes. Every byte in the bad state is hit;
//     after each byte the bad state ends with probability 1 / mean_burst_bytes (burst lengths
//     geometric, mean mean_burst_bytes) and the good state ends with probability
//     fraction / (mean_burst_bytes * (1 - fraction)) (gaps geometric, mean
//     mean_burst_bytes * (1 - fraction) / fraction), which makes the bad state's share, and so
//     the corrupted fraction, `fraction`.
// A hit byte is XORed with a uniform value in 1..255: it always changes, to any other value.
//
// The same seed and the same sequence of byte counts give the same corruption, whatever the
// split of the stream into apply() calls. Not thread-safe: one stream, one thread.
#pragma once

#include <cstddef>
#include <cstdint>
#include <random>

namespace poleslam::emulators {

class ByteCorruptor {
 public:
  /// `fraction` in [0, 1] (0: nothing is corrupted); `mean_burst_bytes` >= 1. Values outside
  /// are clamped (the CLI validates them first).
  ByteCorruptor(double fraction, double mean_burst_bytes, uint64_t seed);

  /// Corrupts `n` bytes at `p` in place. @return how many of them it changed.
  size_t apply(uint8_t* p, size_t n);

  double fraction() const { return fraction_; }
  double mean_burst_bytes() const { return mean_burst_; }
  uint64_t bytes_seen() const { return bytes_seen_; }
  uint64_t bytes_corrupted() const { return bytes_corrupted_; }
  /// Runs of consecutive corrupted bytes started (independent model: each hit byte after an
  /// intact one).
  uint64_t bursts() const { return bursts_; }

 private:
  double fraction_;
  double mean_burst_;
  double p_enter_;  ///< good -> bad per byte
  double p_leave_;  ///< bad -> good per byte
  bool bad_ = false;
  bool last_hit_ = false;
  std::mt19937_64 rng_;
  std::uniform_real_distribution<double> u_{0.0, 1.0};
  std::uniform_int_distribution<int> flip_{1, 255};
  uint64_t bytes_seen_ = 0, bytes_corrupted_ = 0, bursts_ = 0;
};

}  // namespace poleslam::emulators
