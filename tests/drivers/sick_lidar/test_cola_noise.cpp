// CoLa B under line noise (bursts of corrupted bytes, emulators::ByteCorruptor): a corrupted
// length field does not hold back the telegrams after it, every telegram the noise left intact
// is recovered, and a device whose telegrams keep arriving corrupted is not reconnected as if
// it were silent.
#include <doctest/doctest.h>

#include <algorithm>
#include <cstdint>
#include <vector>

#include "emulators/byte_corruptor.hpp"
#include "sick_fakes.hpp"
#include "sick_lidar/cola.hpp"
#include "sick_lidar/scanner.hpp"

using namespace poleslam;
using namespace poleslam::drivers::sick;
using poleslam::test::ack_stream_enable;
using poleslam::test::scan_telegram;

namespace {

constexpr uint32_t kScanPeriodUs = 100000;  // 10 Hz, as the HIL LIDAR

/// `n` scan telegrams (counters 1..n) as they left a noisy line, and which came through intact.
struct NoisyScans {
  std::vector<std::vector<uint8_t>> telegrams;
  std::vector<uint16_t> intact;  ///< scan counters of the telegrams the noise did not touch
};

NoisyScans noisy_scans(int n, double fraction, double burst_bytes, uint64_t seed) {
  emulators::ByteCorruptor noise(fraction, burst_bytes, seed);
  NoisyScans s;
  for (int i = 1; i <= n; ++i) {
    const auto counter = static_cast<uint16_t>(i);
    std::vector<uint8_t> t = scan_telegram(counter, static_cast<uint32_t>(i) * kScanPeriodUs);
    if (noise.apply(t.data(), t.size()) == 0) s.intact.push_back(counter);
    s.telegrams.push_back(std::move(t));
  }
  return s;
}

/// Scan counter of a framed payload, or -1 when it does not decode.
int counter_of(const TelegramView& t) {
  static LmdScanData meta;
  static hal::ScanFrame f;
  if (decode_lmdscandata(ColaVariant::kB, t.data, t.size, {}, &meta, &f) != hal::Status::kOk) {
    return -1;
  }
  return meta.scan_counter;
}

bool contains_all(const std::vector<uint16_t>& got, const std::vector<uint16_t>& want) {
  return std::all_of(want.begin(), want.end(),
                     [&](uint16_t c) { return std::find(got.begin(), got.end(), c) != got.end(); });
}

}  // namespace

TEST_CASE("CoLa B framer: a corrupted length field does not hold back the next telegram") {
  std::vector<uint8_t> a = scan_telegram(1, 1000);
  const std::vector<uint8_t> b = scan_telegram(2, 101000);
  // GIVEN a's length field hit by noise (sync intact): 12,000 bytes, more than a and b hold
  a[4] = 0x00;
  a[5] = 0x00;
  a[6] = 0x2E;
  a[7] = 0xE0;
  REQUIRE(a.size() + b.size() < 12000 + 9);
  std::vector<uint8_t> bytes = a;
  bytes.insert(bytes.end(), b.begin(), b.end());
  // WHEN both arrive, in TCP-sized pieces
  ColaBFramer framer;
  std::vector<FrameEvent> events;
  std::vector<int> counters;
  std::vector<size_t> cuts;
  for (size_t c = 1460; c < bytes.size(); c += 1460) cuts.push_back(c);
  CHECK(test::feed_pieces(framer, bytes, cuts, [&](FrameEvent ev) {
          events.push_back(ev);
          if (ev == FrameEvent::kTelegram) counters.push_back(counter_of(framer.telegram()));
        }) == 0);
  // THEN b is delivered as soon as it is complete, not after 12,000 more bytes
  CHECK(events == std::vector<FrameEvent>{FrameEvent::kRejected, FrameEvent::kTelegram});
  CHECK(counters == std::vector<int>{2});
  CHECK(framer.stats().false_lengths == 1);
  CHECK(framer.stats().rejected == 1);
}

TEST_CASE("CoLa B framer: a good telegram arriving in pieces is never taken for a false length") {
  std::vector<uint8_t> bytes;
  for (uint16_t c = 1; c <= 20; ++c) {
    const std::vector<uint8_t> t = scan_telegram(c, c * kScanPeriodUs);
    bytes.insert(bytes.end(), t.begin(), t.end());
  }
  for (size_t piece : {size_t{1}, size_t{7}, size_t{536}, size_t{1460}}) {
    CAPTURE(piece);
    ColaBFramer framer;
    std::vector<size_t> cuts;
    for (size_t c = piece; c < bytes.size(); c += piece) cuts.push_back(c);
    int telegrams = 0;
    (void)test::feed_pieces(framer, bytes, cuts,
                            [&](FrameEvent ev) { telegrams += ev == FrameEvent::kTelegram; });
    CHECK(telegrams == 20);
    CHECK(framer.stats().rejected == 0);
    CHECK(framer.stats().false_lengths == 0);
  }
}

TEST_CASE("CoLa B framer under burst noise recovers every intact telegram, every seed") {
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    CAPTURE(seed);
    // 5 % of the bytes in bursts of 64 on average (the HIL fault lidar-corrupt-burst).
    const NoisyScans s = noisy_scans(400, 0.05, 64.0, seed);
    std::vector<uint8_t> bytes;
    for (const auto& t : s.telegrams) bytes.insert(bytes.end(), t.begin(), t.end());
    std::vector<size_t> cuts;
    for (size_t c = 1460; c < bytes.size(); c += 1460) cuts.push_back(c);
    ColaBFramer framer;
    std::vector<uint16_t> got;
    (void)test::feed_pieces(framer, bytes, cuts, [&](FrameEvent ev) {
      const int c = ev == FrameEvent::kTelegram ? counter_of(framer.telegram()) : -1;
      if (c >= 0) got.push_back(static_cast<uint16_t>(c));
    });
    MESSAGE("seed " << seed << ": " << s.intact.size() << " of 400 intact, " << got.size()
                    << " decoded, " << framer.stats().false_lengths << " false lengths");
    REQUIRE(s.intact.size() > 40);  // the noise leaves some (about a quarter)
    CHECK(s.intact.size() < 300);   // and destroys most
    CHECK(contains_all(got, s.intact));
    // A corrupted telegram passes the 8-bit XOR one time in 256 and may then decode.
    CHECK(got.size() <= s.intact.size() + 6);
  }
}

TEST_CASE("CoLa adapter on a noisy line: every intact scan delivered at 10 Hz, no reconnect") {
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    CAPTURE(seed);
    const NoisyScans s = noisy_scans(300, 0.05, 64.0, seed);
    test::FakeClock clock;
    test::ScriptedStream stream(clock);
    stream.max_chunk = 1460;
    stream.on_write = [&](const uint8_t* p, size_t n) { (void)ack_stream_enable(stream, p, n); };
    ColaScanner scanner(stream, clock, {});  // watchdog 0.5 s: 5 scans
    static hal::ScanFrame f;
    std::vector<uint16_t> got;
    // One telegram per scan period, each poll()ed for until the period is over.
    for (const auto& t : s.telegrams) {
      const uint64_t end = clock.now_us() + kScanPeriodUs;
      stream.push(t);
      while (clock.now_us() < end) {
        if (scanner.poll(&f, static_cast<uint32_t>(end - clock.now_us())) == hal::Status::kOk) {
          got.push_back(f.scan_counter);
        }
        if (scanner.retry_in_us() > 0) clock.advance(scanner.retry_in_us());
      }
    }
    MESSAGE("seed " << seed << ": " << s.intact.size() << " of 300 intact, " << got.size()
                    << " delivered, " << scanner.stats().watchdog_trips << " watchdog trips");
    CHECK(contains_all(got, s.intact));
    CHECK(scanner.stats().watchdog_trips == 0);
    CHECK(scanner.stats().reconnects == 0);
    CHECK(scanner.stats().telegrams_rejected > 100);
  }
}

TEST_CASE("CoLa adapter: a line on which nothing decodes is reconnected after noisy_watchdog_us") {
  test::FakeClock clock;
  test::ScriptedStream stream(clock);
  stream.on_write = [&](const uint8_t* p, size_t n) { (void)ack_stream_enable(stream, p, n); };
  ColaScannerConfig cfg;
  cfg.timing.noisy_watchdog_us = 2000000;
  ColaScanner scanner(stream, clock, cfg);
  static hal::ScanFrame f;
  // The stream starts (sEA), then every telegram fails its XOR.
  hal::Status st = hal::Status::kTimeout;
  const uint64_t t0 = clock.now_us();
  for (uint16_t c = 1; c <= 40 && st != hal::Status::kStale; ++c) {
    std::vector<uint8_t> t = scan_telegram(c, c * kScanPeriodUs);
    t.back() ^= 0x5A;
    stream.push(t);
    const uint64_t end = clock.now_us() + kScanPeriodUs;
    while (clock.now_us() < end && st != hal::Status::kStale) {
      st = scanner.poll(&f, static_cast<uint32_t>(end - clock.now_us()));
    }
  }
  REQUIRE(st == hal::Status::kStale);
  // Not at watchdog_us (0.5 s): telegrams kept coming. At noisy_watchdog_us.
  CHECK(clock.now_us() - t0 >= 2000000);
  CHECK(clock.now_us() - t0 < 2200000);
  CHECK(scanner.stats().watchdog_trips == 1);
  CHECK(scanner.detail().noisy_watchdog_trips == 1);
  CHECK(scanner.stats().telegrams_rejected >= 19);
}
