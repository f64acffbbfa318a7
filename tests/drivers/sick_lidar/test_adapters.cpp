// Device adapters against scripted streams in simulated time: handshake, streaming, dropped
// scans, device clock wrap, watchdog, reconnect with back-off, baud change ordering.
#include <doctest/doctest.h>

#include <cstring>
#include <string>
#include <vector>

#include "sick_fakes.hpp"
#include "sick_lidar/counters.hpp"
#include "sick_lidar/scanner.hpp"
#include "test_support.hpp"

using namespace poleslam;
using namespace poleslam::drivers::sick;
using poleslam::test::ack_stream_enable;
using poleslam::test::cola_b;
using poleslam::test::scan_telegram;

namespace {

bool wrote(const test::ScriptedStream& s, const std::string& needle) {
  for (const auto& w : s.writes) {
    const std::string str(w.begin(), w.end());
    if (str.find(needle) != std::string::npos) return true;
  }
  return false;
}

}  // namespace

TEST_CASE("device clock unwrapping across the 32-bit wrap") {
  DeviceClockUnwrapper u;
  CHECK(u.unwrap(0xFFFF0000u) == 0xFFFF0000u);
  CHECK(u.unwrap(0xFFFFFF00u) == 0xFFFFFF00u);
  CHECK(u.unwrap(0x00000100u) == 0x100000100ull);
  CHECK(u.wraps() == 1);
  CHECK(u.unwrap(0x7FFFFFFFu) == 0x17FFFFFFFull);
  CHECK(u.unwrap(0xF0000000u) == 0x1F0000000ull);
  CHECK(u.unwrap(0x00000010u) == 0x200000010ull);  // second wrap, step < 2^31
  CHECK(u.wraps() == 2);
  const uint64_t before = u.unwrap(0x00010000u);
  CHECK(u.unwrap(0x00000005u) == before + 1);  // backwards: device restarted, stays monotonic
  CHECK(u.reset_count() == 1);
}

TEST_CASE("scan gap detection with 16-bit wrap") {
  ScanGapDetector g(16);
  CHECK(g.update(65533) == 0);
  CHECK(g.update(65534) == 0);
  CHECK(g.update(65535) == 0);
  CHECK(g.update(0) == 0);  // wrap, no loss
  CHECK(g.update(3) == 2);  // 1 and 2 missing
  CHECK(g.dropped() == 2);
  CHECK(g.update(3) == 0);  // repeat: restart / duplicate, not a loss
  CHECK(g.update(1) == 0);  // backwards
  CHECK(g.reset_count() == 2);
  CHECK(g.update(2) == 0);
  CHECK(g.dropped() == 2);
}

TEST_CASE("CoLa B adapter: handshake, stream, drops, clock wrap") {
  test::FakeClock clock;
  test::ScriptedStream s(clock);
  std::vector<std::vector<uint8_t>> scans;
  const uint32_t t0 = 0xFFFFFFFFu - 50000u;  // the device clock wraps after 2.5 scans
  for (uint16_t i = 0; i < 10; ++i) {
    if (i == 6) continue;  // one scan lost on the way
    scans.push_back(scan_telegram(static_cast<uint16_t>(65530 + i), t0 + i * 20000u));
  }
  s.on_write = [&](const uint8_t* p, size_t n) {
    if (ack_stream_enable(s, p, n))
      for (const auto& t : scans) s.push(t);
  };
  s.max_chunk = 333;  // telegrams arrive torn
  ColaScannerConfig cfg;
  cfg.decode.rssi_reflective_threshold = 2000;
  ColaScanner sc(s, clock, cfg);
  static hal::ScanFrame f;
  std::vector<uint64_t> stamps;
  int got = 0;
  for (int i = 0; i < 40 && got < 9; ++i) {
    const hal::Status st = sc.poll(&f, 20000);
    if (st != hal::Status::kOk) continue;
    ++got;
    stamps.push_back(f.device_stamp_us);
    CHECK(f.beam_count == 361);
    CHECK(f.host_stamp_us > 0);
    if (got == 7) CHECK(f.dropped_before == 1);
  }
  REQUIRE(got == 9);
  CHECK_FALSE(wrote(s, "SetAccessMode"));  // login only when configured
  CHECK(sc.stats().scans_ok == 9);
  CHECK(sc.stats().scans_dropped == 1);
  CHECK(sc.detail().device_clock_wraps == 1);
  CHECK(sc.detail().device_resets == 0);
  for (size_t i = 1; i < stamps.size(); ++i) {
    CHECK(stamps[i] > stamps[i - 1]);
    const uint64_t d = stamps[i] - stamps[i - 1];
    CHECK((d == 20000 || d == 40000));
  }
  int reflective = 0;
  for (int i = 0; i < f.beam_count; ++i) reflective += (f.flags[i] & hal::kBeamReflective) ? 1 : 0;
  CHECK(reflective > 0);
  CHECK(sc.stop() == hal::Status::kOk);
  CHECK(wrote(s, std::string("sEN LMDscandata \x00", 17)));
}

TEST_CASE("CoLa A adapter with login, and a refused login") {
  test::FakeClock clock;
  test::ScriptedStream s(clock);
  bool accept = true;
  s.on_write = [&](const uint8_t* p, size_t n) {
    const std::string w(reinterpret_cast<const char*>(p), n);
    if (w == "\x02sMN SetAccessMode 03 F4724744\x03") {
      const std::string r = accept ? "\x02sAN SetAccessMode 1\x03" : "\x02sAN SetAccessMode 0\x03";
      s.push(reinterpret_cast<const uint8_t*>(r.data()), r.size());
    }
    if (w == "\x02sEN LMDscandata 1\x03") {
      const std::string r = "\x02sEA LMDscandata 1\x03";
      s.push(reinterpret_cast<const uint8_t*>(r.data()), r.size());
      s.push(scan_telegram(7, 1000, true));
      s.push(scan_telegram(8, 21000, true));
    }
  };
  ColaScannerConfig cfg;
  cfg.variant = ColaVariant::kA;
  cfg.login = true;
  static hal::ScanFrame f;
  {
    ColaScanner sc(s, clock, cfg);
    int got = 0;
    for (int i = 0; i < 20 && got < 2; ++i) got += sc.poll(&f, 20000) == hal::Status::kOk;
    CHECK(got == 2);
    CHECK(f.scan_counter == 8);
    REQUIRE(s.writes.size() >= 2);
    CHECK(std::string(s.writes[0].begin(), s.writes[0].end()).find("SetAccessMode") !=
          std::string::npos);
  }
  accept = false;
  s.writes.clear();
  ColaScanner sc2(s, clock, cfg);
  CHECK(sc2.poll(&f, 100000) == hal::Status::kDisconnected);
  CHECK(sc2.detail().naks == 1);
  CHECK_FALSE(wrote(s, "sEN"));
}

TEST_CASE("CoLa adapter: silent device trips the watchdog, then reconnects with back-off") {
  test::FakeClock clock;
  test::ScriptedStream s(clock);
  int enables = 0;
  s.on_write = [&](const uint8_t* p, size_t n) {
    if (!ack_stream_enable(s, p, n)) return;
    ++enables;
    s.push(scan_telegram(static_cast<uint16_t>(enables * 100), 5000));
    // then nothing: the device goes silent
  };
  ColaScannerConfig cfg;
  cfg.timing.watchdog_us = 300000;
  cfg.timing.backoff_initial_us = 100000;
  ColaScanner sc(s, clock, cfg);
  static hal::ScanFrame f;
  REQUIRE(sc.poll(&f, 50000) == hal::Status::kOk);
  hal::Status st = hal::Status::kTimeout;
  const uint64_t t_scan = clock.now_us();
  for (int i = 0; i < 20 && st == hal::Status::kTimeout; ++i) st = sc.poll(&f, 50000);
  CHECK(st == hal::Status::kStale);
  CHECK(clock.now_us() - t_scan >= 300000);
  CHECK(clock.now_us() - t_scan < 400000);
  CHECK(sc.stats().watchdog_trips == 1);
  // During the back-off poll() returns at once.
  CHECK(sc.retry_in_us() > 0);
  CHECK(sc.poll(&f, 0) == hal::Status::kDisconnected);
  clock.advance(sc.retry_in_us());
  int got = 0;
  for (int i = 0; i < 10 && !got; ++i) got = sc.poll(&f, 50000) == hal::Status::kOk;
  CHECK(got == 1);
  CHECK(s.reconnects == 1);
  CHECK(sc.stats().reconnects == 1);
  CHECK(enables == 2);
}

TEST_CASE("CoLa adapter: transport disconnect, failing reconnects back off and double") {
  test::FakeClock clock;
  test::ScriptedStream s(clock);
  s.on_write = [&](const uint8_t* p, size_t n) {
    if (!ack_stream_enable(s, p, n)) return;
    s.push(scan_telegram(1, 1000));
  };
  ColaScannerConfig cfg;
  cfg.timing.backoff_initial_us = 50000;
  cfg.timing.backoff_max_us = 400000;
  ColaScanner sc(s, clock, cfg);
  static hal::ScanFrame f;
  REQUIRE(sc.poll(&f, 50000) == hal::Status::kOk);
  s.disconnected = true;
  s.fail_reconnects = 3;
  CHECK(sc.poll(&f, 50000) == hal::Status::kDisconnected);
  CHECK(sc.detail().disconnects == 1);
  std::vector<uint32_t> waits;
  for (int i = 0; i < 4; ++i) {
    waits.push_back(sc.retry_in_us());
    clock.advance(sc.retry_in_us());
    (void)sc.poll(&f, 0);
  }
  CHECK(waits == std::vector<uint32_t>{50000, 100000, 200000, 400000});
  CHECK(sc.detail().reconnect_failures == 3);
  CHECK(s.reconnects == 4);
  int got = 0;
  for (int i = 0; i < 10 && !got; ++i) got = sc.poll(&f, 50000) == hal::Status::kOk;
  CHECK(got == 1);
  CHECK(sc.stats().reconnects == 1);
}

TEST_CASE("CoLa adapter: corrupted and garbage telegrams are counted, good ones delivered") {
  test::FakeClock clock;
  test::ScriptedStream s(clock);
  s.on_write = [&](const uint8_t* p, size_t n) {
    if (!ack_stream_enable(s, p, n)) return;
    auto bad = scan_telegram(1, 1000);
    bad.back() ^= 0xFF;
    s.push(bad);
    const uint8_t junk[] = {'j', 'u', 'n', 'k'};
    s.push(junk, sizeof(junk));
    s.push(scan_telegram(2, 21000));
  };
  ColaScanner sc(s, clock, {});
  static hal::ScanFrame f;
  int got = 0;
  for (int i = 0; i < 10 && !got; ++i) got = sc.poll(&f, 50000) == hal::Status::kOk;
  REQUIRE(got == 1);
  CHECK(f.scan_counter == 2);
  CHECK(sc.stats().telegrams_rejected == 1);
  CHECK(sc.stats().bytes_discarded >= 4);
}

TEST_CASE("LMS2xx adapter: probe, baud change after the old-speed reply, stream") {
  test::FakeClock clock;
  test::ScriptedStream s(clock);
  emulators::SyntheticScanSource src;
  static hal::ScanFrame scan;
  REQUIRE(src.next_scan(&scan));
  uint8_t data[2048], tel[4096];
  const size_t dn = emulators::encode_lms2xx_scan_data(scan, data, sizeof(data));
  auto push_reply = [&](uint8_t cmd, const uint8_t* d, size_t n) {
    s.rx.push_back(kLmsAck);
    s.push(tel, encode_lms2xx_reply(0x80, cmd, d, n, 0, tel, sizeof(tel)));
  };
  std::vector<uint8_t> modes;
  s.on_write = [&](const uint8_t* p, size_t n) {
    Lms2xxTelegram t;
    REQUIRE(parse_lms2xx({p, n}, false, &t) == hal::Status::kOk);
    const uint8_t ok = 0;
    if (t.command == kLmsCmdStatusRequest) {
      uint8_t st[20] = {'V', '0', '2', '.', '1', '0', ' ', 0x25};
      push_reply(kLmsReplyStatus, st, sizeof(st));
    } else if (t.command == kLmsCmdModeSelect) {
      modes.push_back(t.data[0]);
      push_reply(kLmsReplyModeSelect, &ok, 1);
      if (t.data[0] == kLmsModeContinuousAll)
        for (int i = 0; i < 3; ++i) push_reply(kLmsReplyValues, data, dn);
    }
  };
  Lms2xxScannerConfig cfg;
  cfg.target_baud = 38400;
  Lms2xxScanner sc(s, clock, cfg);
  static hal::ScanFrame f;
  int got = 0;
  for (int i = 0; i < 20 && got < 3; ++i) {
    if (sc.poll(&f, 50000) != hal::Status::kOk) continue;
    ++got;
    CHECK(f.scan_counter == static_cast<uint32_t>(got));  // host sequence
    CHECK(f.device_stamp_us == 0);
  }
  REQUIRE(got == 3);
  CHECK(modes == std::vector<uint8_t>{kLmsModeBaud38400, kLmsModeContinuousAll});
  // First the probe at 9600, then the switch to 38400 only after the A0 reply was consumed.
  REQUIRE(s.bauds.size() == 2);
  CHECK(s.bauds[0] == 9600);
  CHECK(s.bauds[1] == 38400);
  CHECK(sc.detail().baud_changes == 1);
  CHECK(sc.detail().line_baud == 38400);
  CHECK(f.beam_count == 361);
  int reflective = 0;
  for (int i = 0; i < f.beam_count; ++i) {
    CHECK((f.flags[i] & hal::kBeamReflective) == (scan.flags[i] & hal::kBeamReflective));
    reflective += (f.flags[i] & hal::kBeamReflective) ? 1 : 0;
  }
  CHECK(reflective > 0);
  CHECK((f.flags[10] & hal::kBeamOverRange) != 0);
}

TEST_CASE("LMS2xx adapter: never changes the baud rate unless configured; NAK counted") {
  test::FakeClock clock;
  test::ScriptedStream s(clock);
  uint8_t tel[64];
  std::vector<uint8_t> modes;
  s.on_write = [&](const uint8_t* p, size_t n) {
    Lms2xxTelegram t;
    REQUIRE(parse_lms2xx({p, n}, false, &t) == hal::Status::kOk);
    if (t.command == kLmsCmdStatusRequest) {
      uint8_t st[20] = {'V'};
      s.rx.push_back(kLmsAck);
      s.push(tel, encode_lms2xx_reply(0x80, kLmsReplyStatus, st, sizeof(st), 0, tel, sizeof(tel)));
    } else {
      modes.push_back(t.data[0]);
      s.rx.push_back(kLmsNak);  // device refuses to stream
    }
  };
  Lms2xxScanner sc(s, clock, {});
  static hal::ScanFrame f;
  hal::Status st = hal::Status::kTimeout;
  for (int i = 0; i < 10 && st == hal::Status::kTimeout; ++i) st = sc.poll(&f, 50000);
  CHECK(st == hal::Status::kDisconnected);
  CHECK(modes == std::vector<uint8_t>{kLmsModeContinuousAll});
  CHECK(sc.detail().naks == 1);
  CHECK(s.bauds == std::vector<uint32_t>{9600});
}

TEST_CASE("LMS2xx adapter: silent line -> probe timeouts -> back-off") {
  test::FakeClock clock;
  test::ScriptedStream s(clock);
  Lms2xxScannerConfig cfg;
  cfg.target_baud = 500000;
  cfg.timing.reply_timeout_us = 100000;
  Lms2xxScanner sc(s, clock, cfg);
  static hal::ScanFrame f;
  hal::Status st = hal::Status::kTimeout;
  for (int i = 0; i < 20 && st == hal::Status::kTimeout; ++i) st = sc.poll(&f, 50000);
  CHECK(st == hal::Status::kDisconnected);
  // Probed the power-on speed, then the configured one; nothing else was sent.
  CHECK(s.bauds == std::vector<uint32_t>{9600, 500000});
  CHECK(sc.detail().reply_timeouts == 2);
  CHECK(s.writes.size() == 2);
  CHECK(sc.poll(&f, 0) == hal::Status::kDisconnected);
  CHECK(sc.stats().scans_ok == 0);
}
