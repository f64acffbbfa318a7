// CoLa A/B framing, command encoders, message parsing, LMDscandata round trips.
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "emulators/scan_source.hpp"
#include "emulators/sick_emulators.hpp"
#include "sick_lidar/cola.hpp"

using namespace poleslam;
using namespace poleslam::drivers::sick;

namespace {
std::string payload_of_b(const uint8_t* frame, size_t n) {
  REQUIRE(n >= 9);
  return std::string(reinterpret_cast<const char*>(frame + 8), n - 9);
}
}  // namespace

TEST_CASE("CoLa B framing and XOR") {
  const char* p = "sRN LMDscandata";
  uint8_t out[64];
  const size_t n =
      frame_cola_b(reinterpret_cast<const uint8_t*>(p), std::strlen(p), out, sizeof(out));
  REQUIRE(n == std::strlen(p) + 9);
  CHECK(out[0] == 2);
  CHECK(out[3] == 2);
  CHECK(out[7] == std::strlen(p));
  CHECK(out[n - 1] == cola_b_xor(out + 8, n - 9));
  CHECK(frame_cola_b(reinterpret_cast<const uint8_t*>(p), std::strlen(p), out, 10) == 0);
  CHECK(frame_cola_b(nullptr, 0, out, sizeof(out)) == 0);
}

TEST_CASE("CoLa command encoders match the real LMS111 session bytes") {
  uint8_t out[64];
  // From 20210302_lms111.pcapng.json: sMN SetAccessMode 03 F4724744, XOR 0xB3.
  const std::vector<uint8_t> login = {
      0x02, 0x02, 0x02, 0x02, 0x00, 0x00, 0x00, 0x17, 's', 'M', 'N',  ' ',  'S',  'e',  't',  'A',
      'c',  'c',  'e',  's',  's',  'M',  'o',  'd',  'e', ' ', 0x03, 0xF4, 0x72, 0x47, 0x44, 0xB3};
  const size_t n = encode_cola_login(ColaVariant::kB, 3, 0xF4724744u, out, sizeof(out));
  CHECK(std::vector<uint8_t>(out, out + n) == login);
  const size_t a = encode_cola_login(ColaVariant::kA, 3, 0xF4724744u, out, sizeof(out));
  CHECK(std::string(reinterpret_cast<char*>(out), a) == "\x02sMN SetAccessMode 03 F4724744\x03");
  const size_t e = encode_cola_scan_stream(ColaVariant::kB, true, out, sizeof(out));
  CHECK(payload_of_b(out, e) == std::string("sEN LMDscandata \x01", 17));
  const size_t d = encode_cola_scan_stream(ColaVariant::kA, false, out, sizeof(out));
  CHECK(std::string(reinterpret_cast<char*>(out), d) == "\x02sEN LMDscandata 0\x03");
  const size_t r = encode_cola_request_scan(ColaVariant::kA, out, sizeof(out));
  CHECK(std::string(reinterpret_cast<char*>(out), r) == "\x02sRN LMDscandata\x03");
  CHECK(encode_cola_scan_stream(ColaVariant::kB, true, out, 8) == 0);
}

TEST_CASE("CoLa message parsing and first parameter") {
  // The real "sEA LMDscandata 1" reply of the LMS111 (ends 20 01 3C).
  const std::vector<uint8_t> sea = {0x02, 0x02, 0x02, 0x02, 0x00, 0x00, 0x00, 0x11, 's',
                                    'E',  'A',  ' ',  'L',  'M',  'D',  's',  'c',  'a',
                                    'n',  'd',  'a',  't',  'a',  ' ',  0x01, 0x3C};
  ColaBFramer f;
  const uint8_t* p = sea.data();
  size_t len = sea.size();
  REQUIRE(f.feed(&p, &len) == FrameEvent::kTelegram);
  ColaMessage m;
  REQUIRE(parse_cola_message(f.telegram().data, f.telegram().size, &m) == hal::Status::kOk);
  CHECK(std::string(m.type) == "sEA");
  CHECK(std::string(m.name) == "LMDscandata");
  uint32_t v = 0;
  REQUIRE(cola_first_param(ColaVariant::kB, m, &v) == hal::Status::kOk);
  CHECK(v == 1);
  const char* a = "sAN SetAccessMode 1";
  REQUIRE(parse_cola_message(reinterpret_cast<const uint8_t*>(a), std::strlen(a), &m) ==
          hal::Status::kOk);
  REQUIRE(cola_first_param(ColaVariant::kA, m, &v) == hal::Status::kOk);
  CHECK(v == 1);
  const char* bad = "sAN";
  CHECK(parse_cola_message(reinterpret_cast<const uint8_t*>(bad), 3, &m) ==
        hal::Status::kMalformed);
  const char* sfa = "sFA 5";
  REQUIRE(parse_cola_message(reinterpret_cast<const uint8_t*>(sfa), 5, &m) == hal::Status::kOk);
  CHECK(std::string(m.type) == "sFA");
}

TEST_CASE("CoLa A framer: torn telegrams, garbage, oversize") {
  const std::string t1 = "\x02sAN SetAccessMode 1\x03";
  std::string s = "junk" + std::string("\x02sEA LMD") + t1 + t1;
  ColaAFramer f;
  const uint8_t* p = reinterpret_cast<const uint8_t*>(s.data());
  size_t len = s.size();
  int good = 0, rejected = 0;
  for (;;) {
    const FrameEvent ev = f.feed(&p, &len);
    if (ev == FrameEvent::kNeedMore) break;
    if (ev == FrameEvent::kTelegram) {
      ++good;
      CHECK(std::string(reinterpret_cast<const char*>(f.telegram().data), f.telegram().size) ==
            "sAN SetAccessMode 1");
    }
    if (ev == FrameEvent::kRejected) ++rejected;
  }
  CHECK(good == 2);
  CHECK(rejected == 1);
  CHECK(f.stats().bytes_discarded == 4 + 8);

  std::string huge = "\x02" + std::string(ColaAFramer::kMaxPayload + 10, 'A') + "\x03" + t1;
  ColaAFramer g;
  p = reinterpret_cast<const uint8_t*>(huge.data());
  len = huge.size();
  good = 0;
  for (;;) {
    const FrameEvent ev = g.feed(&p, &len);
    if (ev == FrameEvent::kNeedMore) break;
    if (ev == FrameEvent::kTelegram) ++good;
  }
  CHECK(good == 1);
  CHECK(g.stats().oversize == 1);
}

TEST_CASE("LMDscandata round trip through the emulator encoder, both variants") {
  emulators::SyntheticScanSource src;
  static hal::ScanFrame in, out;
  REQUIRE(src.next_scan(&in));
  emulators::LmdCounters c;
  c.telegram_counter = 0x1234;
  c.scan_counter = 0xFFFF;
  c.time_since_startup_us = 0xFFFFFF00u;
  c.time_of_transmission_us = 0x100;
  c.scan_frequency = 2500;
  static uint8_t payload[40000];
  for (bool ascii : {false, true}) {
    CAPTURE(ascii);
    const size_t n =
        emulators::encode_lmdscandata_payload(ascii, "sSN", in, c, payload, sizeof(payload));
    REQUIRE(n > 0);
    LmdScanData meta;
    ColaDecodeOptions opt;
    opt.rssi_reflective_threshold = 2000;
    REQUIRE(decode_lmdscandata(ascii ? ColaVariant::kA : ColaVariant::kB, payload, n, opt, &meta,
                               &out) == hal::Status::kOk);
    CHECK(meta.telegram_counter == 0x1234);
    CHECK(meta.scan_counter == 0xFFFF);
    CHECK(meta.time_since_startup_us == 0xFFFFFF00u);
    CHECK(meta.scan_frequency == 2500);
    CHECK(out.scan_frequency_hz == doctest::Approx(25.0));
    CHECK(meta.channel16_count == 2);
    CHECK(meta.has_name);
    CHECK(std::string(meta.device_name) == "PoleSLAM emulator");
    CHECK(meta.trailing_bytes == 0);
    REQUIRE(out.beam_count == in.beam_count);
    CHECK(out.has_rssi);
    CHECK(out.start_angle_rad == doctest::Approx(in.start_angle_rad).epsilon(1e-5));
    CHECK(out.step_rad == doctest::Approx(in.step_rad).epsilon(1e-4));
    int reflective = 0;
    for (int i = 0; i < in.beam_count; ++i) {
      CHECK((out.flags[i] & hal::kBeamValid) == (in.flags[i] & hal::kBeamValid));
      CHECK((out.flags[i] & hal::kBeamReflective) == (in.flags[i] & hal::kBeamReflective));
      if (in.flags[i] & hal::kBeamValid) CHECK(std::fabs(out.range_m[i] - in.range_m[i]) < 0.0006);
      reflective += (out.flags[i] & hal::kBeamReflective) ? 1 : 0;
    }
    CHECK(reflective > 0);
    // Every truncation is rejected, never read past the end (ASan build).
    for (size_t k = 0; k + 1 < n; k += (n / 97) + 1) {
      CHECK(decode_lmdscandata(ascii ? ColaVariant::kA : ColaVariant::kB, payload, k, opt, &meta,
                               &out) != hal::Status::kOk);
    }
  }
}

TEST_CASE("LMDscandata decoder rejects other commands and bad tokens") {
  LmdScanData meta;
  static hal::ScanFrame out;
  const char* other = "sRA FirmwareVersion 1";
  CHECK(decode_lmdscandata(ColaVariant::kA, reinterpret_cast<const uint8_t*>(other),
                           std::strlen(other), {}, &meta, &out) == hal::Status::kUnsupported);
  const char* bad = "sSN LMDscandata 1 1 XYZ";
  CHECK(decode_lmdscandata(ColaVariant::kA, reinterpret_cast<const uint8_t*>(bad), std::strlen(bad),
                           {}, &meta, &out) == hal::Status::kMalformed);
  const char* toolong = "sSN LMDscandata 1 1 123456789";
  CHECK(decode_lmdscandata(ColaVariant::kA, reinterpret_cast<const uint8_t*>(toolong),
                           std::strlen(toolong), {}, &meta, &out) == hal::Status::kMalformed);
  CHECK(decode_lmdscandata(ColaVariant::kB, nullptr, 0, {}, &meta, &out) ==
        hal::Status::kInvalidArgument);
}
