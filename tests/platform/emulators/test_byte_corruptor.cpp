// The line-noise model of the HIL fault proxy: the corrupted fraction and the burst lengths it
// promises, over several seeds, and its determinism.
#include <doctest/doctest.h>

#include <cstdint>
#include <vector>

#include "emulators/byte_corruptor.hpp"

using poleslam::emulators::ByteCorruptor;

namespace {

struct Measured {
  double fraction = 0.0;
  double mean_run = 0.0;  ///< mean length of the runs of consecutive changed bytes
  uint64_t runs = 0;
  uint64_t changed = 0;
};

/// Runs `n` bytes (a repeating pattern) through `c` in pieces of 1..1000 bytes and measures
/// what changed by comparing with the original.
Measured measure(ByteCorruptor& c, size_t n) {
  std::vector<uint8_t> clean(n), bytes(n);
  for (size_t i = 0; i < n; ++i) clean[i] = static_cast<uint8_t>(i * 37u + 11u);
  bytes = clean;
  for (size_t at = 0, piece = 1; at < n; at += piece, piece = piece % 1000 + 7) {
    const size_t len = at + piece > n ? n - at : piece;
    (void)c.apply(bytes.data() + at, len);
  }
  Measured m;
  bool in_run = false;
  for (size_t i = 0; i < n; ++i) {
    const bool hit = bytes[i] != clean[i];
    m.changed += hit;
    if (hit && !in_run) ++m.runs;
    in_run = hit;
  }
  m.fraction = static_cast<double>(m.changed) / static_cast<double>(n);
  m.mean_run = m.runs > 0 ? static_cast<double>(m.changed) / static_cast<double>(m.runs) : 0.0;
  return m;
}

}  // namespace

TEST_CASE("burst corruption: the fraction and the mean burst length asked for, every seed") {
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    CAPTURE(seed);
    ByteCorruptor c(0.05, 64.0, seed);
    const Measured m = measure(c, 2000000);
    // 2e6 bytes hold ~1,560 bursts: the sampling error of either mean is a few per cent.
    CHECK(m.fraction == doctest::Approx(0.05).epsilon(0.12));
    // Two bursts separated by no intact byte are one run: slightly longer than 64 on average.
    CHECK(m.mean_run == doctest::Approx(64.0).epsilon(0.12));
    CHECK(m.changed == c.bytes_corrupted());
    CHECK(m.runs == c.bursts());
    CHECK(c.bytes_seen() == 2000000);
  }
}

TEST_CASE("independent corruption: bytes hit on their own at the probability asked for") {
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    CAPTURE(seed);
    ByteCorruptor c(0.05, 1.0, seed);
    const Measured m = measure(c, 1000000);
    CHECK(m.fraction == doctest::Approx(0.05).epsilon(0.05));
    // Runs of independent hits: geometric, mean 1 / (1 - P).
    CHECK(m.mean_run == doctest::Approx(1.0 / 0.95).epsilon(0.03));
    CHECK(m.changed == c.bytes_corrupted());
  }
}

TEST_CASE("corruption is the same for the same seed, however the stream is split") {
  std::vector<uint8_t> a(100000, 0x5a), b(100000, 0x5a), d(100000, 0x5a);
  ByteCorruptor ca(0.05, 64.0, 7), cb(0.05, 64.0, 7), cd(0.05, 64.0, 8);
  (void)ca.apply(a.data(), a.size());
  for (size_t at = 0; at < b.size(); at += 1000) (void)cb.apply(b.data() + at, 1000);
  (void)cd.apply(d.data(), d.size());
  CHECK(a == b);
  CHECK(a != d);
  CHECK(ca.bytes_corrupted() > 0);
}

TEST_CASE("no corruption at fraction 0; every byte hit at fraction 1") {
  std::vector<uint8_t> bytes(4096, 0x02);
  ByteCorruptor none(0.0, 64.0, 1);
  CHECK(none.apply(bytes.data(), bytes.size()) == 0);
  CHECK(bytes == std::vector<uint8_t>(4096, 0x02));
  ByteCorruptor all(1.0, 1.0, 1);
  CHECK(all.apply(bytes.data(), bytes.size()) == bytes.size());
  for (uint8_t v : bytes) CHECK(v != 0x02);
}
