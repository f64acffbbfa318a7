// GyroDecoder driven with hand-constructed frames: scaling and sign for every layout, and every
// fault of the fault table with the exact counter, Fault and (absence of) sample it must give.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "can_gyro/gyro_decoder.hpp"
#include "units/angle.hpp"

using poleslam::hal::CanFrame;
using poleslam::hal::Status;
using poleslam::hal::YawRateSample;
namespace cg = poleslam::drivers::can_gyro;

namespace {

constexpr uint64_t kT0 = 1000000;
constexpr uint64_t kP = 10000;  // 100 Hz

// 0.5 rad/s per count is exact in binary, so boundary tests compare exactly.
cg::Config exact_config() {
  cg::Config c;
  c.rate_lsb_radps = 0.5;
  c.max_rate_radps = 10.0;
  c.stale_timeout_us = 100000;
  return c;
}

cg::Config seq_config() {
  cg::Config c = exact_config();
  c.sequence_byte = 2;
  return c;
}

// A TPDO with `counts` as `bits`-wide little-endian two's complement at `offset`, optionally a
// sequence byte; the DLC is the smallest that holds everything.
CanFrame rate_frame(int64_t counts, uint64_t t, int seq = -1, int seq_byte = 2, int bits = 16,
                    int offset = 0, uint32_t id = 0x185) {
  CanFrame f;
  f.id = id;
  const uint32_t v = static_cast<uint32_t>(counts);  // two's complement bit pattern
  for (int i = 0; i < bits / 8; ++i) f.data[offset + i] = static_cast<uint8_t>(v >> (8 * i));
  int dlc = offset + bits / 8;
  if (seq >= 0) {
    f.data[seq_byte] = static_cast<uint8_t>(seq);
    if (seq_byte + 1 > dlc) dlc = seq_byte + 1;
  }
  f.dlc = static_cast<uint8_t>(dlc);
  f.stamp_us = t;
  return f;
}

CanFrame heartbeat(uint8_t node, uint8_t state, uint64_t t) {
  CanFrame f;
  f.id = 0x700u + node;
  f.dlc = 1;
  f.data[0] = state;
  f.stamp_us = t;
  return f;
}

// A sample the decoder must never have written: refusals leave *out untouched.
YawRateSample sentinel() {
  YawRateSample s;
  s.stamp_us = 4242;
  s.rate_radps = -77.0;
  return s;
}

bool untouched(const YawRateSample& s) {
  return s.stamp_us == 4242 && s.rate_radps == -77.0;
}

}  // namespace

TEST_CASE("validate() accepts the defaults and names each bad field") {
  const char* why = "not written";
  CHECK(cg::GyroDecoder::validate(cg::Config{}, &why) == Status::kOk);
  CHECK(why == nullptr);
  CHECK(cg::GyroDecoder::validate(exact_config(), nullptr) == Status::kOk);
  CHECK(cg::GyroDecoder::validate(seq_config(), nullptr) == Status::kOk);

  struct Bad {
    const char* field;
    void (*mutate)(cg::Config&);
  };
  const Bad bad[] = {
      {"cob_id", [](cg::Config& c) { c.cob_id = 0x800; }},
      {"rate_bits", [](cg::Config& c) { c.rate_bits = 24; }},
      {"rate_bits", [](cg::Config& c) { c.rate_bits = 8; }},
      {"rate_offset", [](cg::Config& c) { c.rate_offset = 7; }},  // 7 + 2 > 8
      {"rate_offset",
       [](cg::Config& c) {
         c.rate_bits = 32;
         c.rate_offset = 5;  // 5 + 4 > 8
       }},
      {"rate_lsb_radps", [](cg::Config& c) { c.rate_lsb_radps = 0.0; }},
      {"rate_lsb_radps", [](cg::Config& c) { c.rate_lsb_radps = -1e-3; }},
      {"rate_lsb_radps",
       [](cg::Config& c) { c.rate_lsb_radps = std::numeric_limits<double>::quiet_NaN(); }},
      {"rate_lsb_radps",
       [](cg::Config& c) { c.rate_lsb_radps = std::numeric_limits<double>::infinity(); }},
      {"direction", [](cg::Config& c) { c.direction = 0; }},
      {"direction", [](cg::Config& c) { c.direction = 2; }},
      {"sequence_byte", [](cg::Config& c) { c.sequence_byte = 8; }},
      {"sequence_byte", [](cg::Config& c) { c.sequence_byte = -2; }},
      {"sequence_byte", [](cg::Config& c) { c.sequence_byte = 1; }},  // inside bytes 0..1
      {"sequence_byte",
       [](cg::Config& c) {
         c.rate_offset = 4;
         c.rate_bits = 32;
         c.sequence_byte = 7;  // inside bytes 4..7
       }},
      {"max_rate_radps", [](cg::Config& c) { c.max_rate_radps = 0.0; }},
      {"max_rate_radps",
       [](cg::Config& c) { c.max_rate_radps = std::numeric_limits<double>::infinity(); }},
      {"max_rate_radps",
       [](cg::Config& c) { c.max_rate_radps = std::numeric_limits<double>::quiet_NaN(); }},
      {"node_id", [](cg::Config& c) { c.node_id = 128; }},
      {"heartbeat_timeout_us",
       [](cg::Config& c) {
         c.node_id = 0;
         c.heartbeat_timeout_us = 200000;
       }},
      {"cob_id",
       [](cg::Config& c) {
         c.cob_id = 0x705;  // node 5's heartbeat
       }},
  };
  for (const Bad& b : bad) {
    cg::Config c = exact_config();
    b.mutate(c);
    why = nullptr;
    CAPTURE(b.field);
    CHECK(cg::GyroDecoder::validate(c, &why) == Status::kInvalidArgument);
    REQUIRE(why != nullptr);
    CAPTURE(why);
    CHECK(std::string(why).find(b.field) != std::string::npos);
  }

  // Edges that are fine: the last bytes exactly, the sequence byte right after the rate.
  cg::Config c = exact_config();
  c.rate_bits = 32;
  c.rate_offset = 4;
  c.sequence_byte = 3;
  CHECK(cg::GyroDecoder::validate(c, nullptr) == Status::kOk);
  c.node_id = 0;
  c.cob_id = 0x705;  // no heartbeat listened to: no collision
  CHECK(cg::GyroDecoder::validate(c, nullptr) == Status::kOk);
}

TEST_CASE("an invalid config refuses to decode; a null out is refused") {
  cg::Config c = exact_config();
  c.rate_bits = 12;
  cg::GyroDecoder bad(c);
  YawRateSample s = sentinel();
  CHECK(bad.on_frame(rate_frame(10, kT0), &s) == Status::kInvalidArgument);
  CHECK(bad.check(kT0) == Status::kInvalidArgument);
  CHECK(untouched(s));
  CHECK(bad.stats().rate_frames == 0);
  cg::GyroDecoder good(exact_config());
  CHECK(good.on_frame(rate_frame(10, kT0), nullptr) == Status::kInvalidArgument);
  CHECK(good.stats().rate_frames == 0);
}

TEST_CASE("16-bit: exact scaling, sign, byte order and direction") {
  cg::Config c;
  c.rate_lsb_radps = 1e-3;
  c.max_rate_radps = 100.0;  // the whole 16-bit range is plausible here
  cg::GyroDecoder dec(c);
  YawRateSample s;

  // 0xFB2E little endian = -1234 counts.
  CanFrame f;
  f.id = 0x185;
  f.dlc = 2;
  f.data[0] = 0x2E;
  f.data[1] = 0xFB;
  f.stamp_us = kT0;
  REQUIRE(dec.on_frame(f, &s) == Status::kOk);
  CHECK(s.stamp_us == kT0);
  CHECK(s.rate_radps == -1234.0 * 1e-3);
  CHECK(dec.last_fault() == cg::Fault::kNone);

  f.data[0] = 0xD2;  // 0x04D2 = +1234
  f.data[1] = 0x04;
  f.stamp_us = kT0 + kP;
  REQUIRE(dec.on_frame(f, &s) == Status::kOk);
  CHECK(s.rate_radps == 1234.0 * 1e-3);
  CHECK(s.stamp_us == kT0 + kP);

  REQUIRE(dec.on_frame(rate_frame(-1, kT0 + 2 * kP), &s) == Status::kOk);
  CHECK(s.rate_radps == -1e-3);
  REQUIRE(dec.on_frame(rate_frame(0, kT0 + 3 * kP), &s) == Status::kOk);
  CHECK(s.rate_radps == 0.0);
  REQUIRE(dec.on_frame(rate_frame(32766, kT0 + 4 * kP), &s) == Status::kOk);  // one below max
  CHECK(s.rate_radps == 32766.0 * 1e-3);
  REQUIRE(dec.on_frame(rate_frame(-32767, kT0 + 5 * kP), &s) == Status::kOk);  // one above min
  CHECK(s.rate_radps == -32767.0 * 1e-3);
  CHECK(dec.stats().samples == 6);
  CHECK(dec.stats().rate_frames == 6);
  CHECK(dec.healthy());

  SUBCASE("direction -1 (upside down) flips the sign exactly") {
    cg::Config d = c;
    d.direction = -1;
    cg::GyroDecoder flipped(d);
    f.data[0] = 0x2E;
    f.data[1] = 0xFB;
    REQUIRE(flipped.on_frame(f, &s) == Status::kOk);
    CHECK(s.rate_radps == 1234.0 * 1e-3);
    CHECK(flipped.counts_to_radps(1000) == -1.0);
  }
}

TEST_CASE("default config: 0.01 deg/s per count, CCW positive") {
  cg::GyroDecoder dec(cg::Config{});
  YawRateSample s;
  REQUIRE(dec.on_frame(rate_frame(9000, kT0), &s) == Status::kOk);  // 90 deg/s
  CHECK(s.rate_radps == doctest::Approx(poleslam::units::kHalfPi).epsilon(1e-12));
  REQUIRE(dec.on_frame(rate_frame(-100, kT0 + kP), &s) == Status::kOk);  // -1 deg/s
  CHECK(s.rate_radps == doctest::Approx(-poleslam::units::kDegToRad).epsilon(1e-12));
}

TEST_CASE("32-bit at an offset, unused bytes ignored") {
  cg::Config c;
  c.rate_bits = 32;
  c.rate_offset = 3;
  c.rate_lsb_radps = 1e-5;
  cg::GyroDecoder dec(c);
  YawRateSample s;
  CanFrame f;
  f.id = 0x185;
  f.dlc = 8;
  f.data[0] = 0xAA;  // junk around the value
  f.data[1] = 0xBB;
  f.data[2] = 0xCC;
  f.data[3] = 0x40;  // 0x0001E240 = 123456
  f.data[4] = 0xE2;
  f.data[5] = 0x01;
  f.data[6] = 0x00;
  f.data[7] = 0xDD;
  f.stamp_us = kT0;
  REQUIRE(dec.on_frame(f, &s) == Status::kOk);
  CHECK(s.rate_radps == 123456.0 * 1e-5);
  f.data[3] = 0xC0;  // 0xFFFE1DC0 = -123456
  f.data[4] = 0x1D;
  f.data[5] = 0xFE;
  f.data[6] = 0xFF;
  f.stamp_us = kT0 + kP;
  REQUIRE(dec.on_frame(f, &s) == Status::kOk);
  CHECK(s.rate_radps == -123456.0 * 1e-5);
  REQUIRE(dec.on_frame(rate_frame(-5, kT0 + 2 * kP, -1, 2, 32, 3), &s) == Status::kOk);
  CHECK(s.rate_radps == -5.0 * 1e-5);
  // DLC 6 does not reach byte 6 of the value.
  f.dlc = 6;
  f.stamp_us = kT0 + 3 * kP;
  s = sentinel();
  CHECK(dec.on_frame(f, &s) == Status::kMalformed);
  CHECK(untouched(s));
  CHECK(dec.stats().malformed == 1);
  CHECK(dec.last_fault() == cg::Fault::kMalformed);
}

TEST_CASE("short DLC on our id is malformed, counted, and emits nothing") {
  cg::GyroDecoder dec(seq_config());  // needs bytes 0..2
  YawRateSample s = sentinel();
  CanFrame f = rate_frame(3, kT0, 1);
  f.dlc = 2;  // the value fits, the sequence byte does not
  CHECK(dec.on_frame(f, &s) == Status::kMalformed);
  CHECK(dec.last_fault() == cg::Fault::kMalformed);
  f.dlc = 0;
  CHECK(dec.on_frame(f, &s) == Status::kMalformed);
  CHECK(untouched(s));
  CHECK(dec.stats().malformed == 2);
  CHECK(dec.stats().rate_frames == 2);
  CHECK(dec.stats().samples == 0);
  CHECK_FALSE(dec.healthy());
  // A malformed frame is no reference: the next good one is not out of order or a duplicate.
  REQUIRE(dec.on_frame(rate_frame(3, kT0 + 1, 1), &s) == Status::kOk);
  CHECK(s.rate_radps == 1.5);
}

TEST_CASE("foreign, RTR, extended, error and oversized frames are ignored") {
  cg::GyroDecoder dec(exact_config());
  YawRateSample s = sentinel();
  CanFrame f = rate_frame(4, kT0);

  CanFrame other = f;
  other.id = 0x181;  // a wheel drive's TPDO1
  CHECK(dec.on_frame(other, &s) == Status::kWouldBlock);
  CHECK(dec.last_fault() == cg::Fault::kIgnored);

  CanFrame rtr = f;
  rtr.id = 0x185 | CanFrame::kRtrFlag;
  CHECK(dec.on_frame(rtr, &s) == Status::kWouldBlock);
  CHECK(dec.last_fault() == cg::Fault::kIgnored);

  CanFrame ext = f;
  ext.id = 0x185 | CanFrame::kExtendedFlag;
  CHECK(dec.on_frame(ext, &s) == Status::kWouldBlock);
  CHECK(dec.last_fault() == cg::Fault::kIgnored);

  CanFrame err = f;
  err.id = CanFrame::kErrorFlag | 0x185;  // error class bits that look like our id
  CHECK(dec.on_frame(err, &s) == Status::kWouldBlock);
  CHECK(dec.last_fault() == cg::Fault::kBusError);

  CanFrame big = f;
  big.dlc = 9;
  CHECK(dec.on_frame(big, &s) == Status::kWouldBlock);
  CHECK(dec.last_fault() == cg::Fault::kIgnored);

  CHECK(untouched(s));
  CHECK(dec.stats().ignored == 5);
  CHECK(dec.stats().bus_errors == 1);
  CHECK(dec.stats().rate_frames == 0);
  CHECK(dec.stats().samples == 0);
  // None of them was a reference: the real frame with the same stamp is taken.
  REQUIRE(dec.on_frame(f, &s) == Status::kOk);
  CHECK(s.rate_radps == 2.0);
}

TEST_CASE("|rate| above max_rate_radps is implausible: refused, counted; the limit is fine") {
  cg::GyroDecoder dec(exact_config());  // 0.5 rad/s per count, max 10 rad/s
  YawRateSample s;
  REQUIRE(dec.on_frame(rate_frame(20, kT0), &s) == Status::kOk);
  CHECK(s.rate_radps == 10.0);
  REQUIRE(dec.on_frame(rate_frame(-20, kT0 + kP), &s) == Status::kOk);
  CHECK(s.rate_radps == -10.0);
  s = sentinel();
  CHECK(dec.on_frame(rate_frame(21, kT0 + 2 * kP), &s) == Status::kWouldBlock);
  CHECK(dec.last_fault() == cg::Fault::kImplausible);
  CHECK(dec.on_frame(rate_frame(-21, kT0 + 3 * kP), &s) == Status::kWouldBlock);
  CHECK(dec.last_fault() == cg::Fault::kImplausible);
  CHECK(untouched(s));
  CHECK(dec.stats().implausible == 2);
  CHECK(dec.stats().samples == 2);
  CHECK(dec.stats().saturated == 0);
  // A refused reading is still in order: the next frame is no out-of-order or missing one.
  REQUIRE(dec.on_frame(rate_frame(1, kT0 + 4 * kP), &s) == Status::kOk);
  CHECK(dec.last_fault() == cg::Fault::kNone);
}

TEST_CASE("an LSB so large that the rate overflows to infinity never emits a non-finite rate") {
  cg::Config c = exact_config();
  c.rate_lsb_radps = 1e308;  // finite, so valid; 2 counts overflow
  c.max_rate_radps = std::numeric_limits<double>::max();
  REQUIRE(cg::GyroDecoder::validate(c, nullptr) == Status::kOk);
  cg::GyroDecoder dec(c);
  YawRateSample s = sentinel();
  CHECK(dec.on_frame(rate_frame(2, kT0), &s) == Status::kWouldBlock);
  CHECK(dec.last_fault() == cg::Fault::kImplausible);
  CHECK(untouched(s));
  REQUIRE(dec.on_frame(rate_frame(1, kT0 + kP), &s) == Status::kOk);
  CHECK(s.rate_radps == 1e308);
}

TEST_CASE("saturated readings (integer extremes) are refused and counted apart") {
  SUBCASE("16 bit") {
    cg::Config c = exact_config();
    c.rate_lsb_radps = 1e-4;  // 32767 counts = 3.28 rad/s: plausible, but saturated
    cg::GyroDecoder dec(c);
    YawRateSample s = sentinel();
    CHECK(dec.on_frame(rate_frame(32767, kT0), &s) == Status::kWouldBlock);
    CHECK(dec.last_fault() == cg::Fault::kSaturated);
    CHECK(dec.on_frame(rate_frame(-32768, kT0 + kP), &s) == Status::kWouldBlock);
    CHECK(dec.last_fault() == cg::Fault::kSaturated);
    CHECK(untouched(s));
    CHECK(dec.stats().saturated == 2);
    CHECK(dec.stats().implausible == 0);
    CHECK(dec.stats().samples == 0);
    REQUIRE(dec.on_frame(rate_frame(32766, kT0 + 2 * kP), &s) == Status::kOk);
    CHECK(s.rate_radps == 32766.0 * 1e-4);
  }
  SUBCASE("32 bit") {
    cg::Config c = exact_config();
    c.rate_bits = 32;
    c.rate_lsb_radps = 1e-9;
    cg::GyroDecoder dec(c);
    YawRateSample s = sentinel();
    CHECK(dec.on_frame(rate_frame(INT32_MAX, kT0, -1, 2, 32), &s) == Status::kWouldBlock);
    CHECK(dec.on_frame(rate_frame(INT32_MIN, kT0 + kP, -1, 2, 32), &s) == Status::kWouldBlock);
    CHECK(dec.last_fault() == cg::Fault::kSaturated);
    CHECK(untouched(s));
    CHECK(dec.stats().saturated == 2);
    REQUIRE(dec.on_frame(rate_frame(INT32_MIN + 1, kT0 + 2 * kP, -1, 2, 32), &s) == Status::kOk);
    CHECK(s.rate_radps == -2147483647.0 * 1e-9);
  }
  SUBCASE("saturation wins over implausibility") {
    cg::Config c = exact_config();  // 32767 * 0.5 rad/s is far above 10 rad/s
    cg::GyroDecoder dec(c);
    YawRateSample s;
    CHECK(dec.on_frame(rate_frame(32767, kT0), &s) == Status::kWouldBlock);
    CHECK(dec.last_fault() == cg::Fault::kSaturated);
    CHECK(dec.stats().saturated == 1);
    CHECK(dec.stats().implausible == 0);
  }
}

TEST_CASE("stamps: an earlier frame is out of order, an equal one is refused as same stamp") {
  cg::GyroDecoder dec(exact_config());
  YawRateSample s;
  REQUIRE(dec.on_frame(rate_frame(2, kT0 + 2000), &s) == Status::kOk);
  s = sentinel();
  CHECK(dec.on_frame(rate_frame(4, kT0 + 1500), &s) == Status::kWouldBlock);
  CHECK(dec.last_fault() == cg::Fault::kOutOfOrder);
  CHECK(dec.stats().out_of_order == 1);
  CHECK(dec.on_frame(rate_frame(6, kT0 + 2000), &s) == Status::kWouldBlock);
  CHECK(dec.last_fault() == cg::Fault::kSameStamp);
  CHECK(dec.stats().same_stamp == 1);
  CHECK(untouched(s));
  CHECK(dec.stats().samples == 1);
  REQUIRE(dec.on_frame(rate_frame(6, kT0 + 2001), &s) == Status::kOk);
  CHECK(s.stamp_us == kT0 + 2001);
  CHECK(s.rate_radps == 3.0);
  // A refused reading is a stamp reference too: its twin stamp is refused.
  CHECK(dec.on_frame(rate_frame(100, kT0 + 3000), &s) == Status::kWouldBlock);  // implausible
  CHECK(dec.on_frame(rate_frame(1, kT0 + 3000), &s) == Status::kWouldBlock);
  CHECK(dec.last_fault() == cg::Fault::kSameStamp);
  CHECK(dec.stats().same_stamp == 2);
}

TEST_CASE(
    "sequence byte: a counter that restarts without a silence or a boot-up recovers by stale") {
  // A node whose counter jumps back (60 -> 0) with no heartbeat and no pause: its frames look
  // old and are refused, so no sample is emitted, the decoder goes stale after stale_timeout_us
  // and then takes the new counter. The loss is bounded by the timeout, not by the 128 frames
  // the counter needs to look new again.
  cg::GyroDecoder dec(seq_config());  // stale after 100 ms
  YawRateSample s;
  uint64_t t = kT0;
  for (int q = 1; q <= 60; ++q)
    REQUIRE(dec.on_frame(rate_frame(1, t += 10000, q), &s) == Status::kOk);
  int refused = 0;
  int q = 0;
  while (dec.on_frame(rate_frame(1, t += 10000, q++), &s) != Status::kOk) {
    ++refused;
    REQUIRE(refused < 128);
  }
  CHECK(refused == 10);  // the frames of the 100 ms timeout
  CHECK(dec.stats().out_of_order == 10);
  CHECK(dec.stats().stale_events == 1);
  CHECK(dec.stats().missing == 0);
  // The new counter is the reference now: the next frames are in order.
  REQUIRE(dec.on_frame(rate_frame(1, t += 10000, q++), &s) == Status::kOk);
  CHECK(dec.healthy());
  CHECK(dec.stats().missing == 0);
}

TEST_CASE("sequence byte: a frame refused for its stamp is not counted as missing as well") {
  cg::GyroDecoder dec(seq_config());
  YawRateSample s;
  REQUIRE(dec.on_frame(rate_frame(1, kT0, 7), &s) == Status::kOk);
  CHECK(dec.on_frame(rate_frame(1, kT0, 8), &s) == Status::kWouldBlock);  // stamped like 7
  CHECK(dec.last_fault() == cg::Fault::kSameStamp);
  CHECK(dec.stats().same_stamp == 1);
  // 8 was received (and refused): 9 follows it with no gap.
  REQUIRE(dec.on_frame(rate_frame(1, kT0 + 20000, 9), &s) == Status::kOk);
  CHECK(dec.stats().missing == 0);
  // A gap before a refused frame still counts: 9 -> 12 (10, 11 lost), 12 refused, 13 fine.
  CHECK(dec.on_frame(rate_frame(1, kT0 + 10000, 12), &s) == Status::kWouldBlock);
  CHECK(dec.last_fault() == cg::Fault::kOutOfOrder);
  CHECK(dec.stats().missing == 2);
  REQUIRE(dec.on_frame(rate_frame(1, kT0 + 40000, 13), &s) == Status::kOk);
  CHECK(dec.stats().missing == 2);
  CHECK(dec.stats().samples == 3);
}

TEST_CASE("sequence byte: duplicates and steps back refused; gaps counted; 255 -> 0 is no fault") {
  cg::GyroDecoder dec(seq_config());
  YawRateSample s;
  uint64_t t = kT0;
  REQUIRE(dec.on_frame(rate_frame(1, t, 7), &s) == Status::kOk);

  // The same frame again (later receive stamp): duplicate.
  s = sentinel();
  CHECK(dec.on_frame(rate_frame(1, t += 100, 7), &s) == Status::kWouldBlock);
  CHECK(dec.last_fault() == cg::Fault::kDuplicate);
  CHECK(dec.stats().duplicates == 1);
  CHECK(untouched(s));

  // 7 -> 9: one frame missing, the sample is still good.
  REQUIRE(dec.on_frame(rate_frame(2, t += kP, 9), &s) == Status::kOk);
  CHECK(dec.last_fault() == cg::Fault::kMissing);
  CHECK(dec.stats().missing == 1);
  CHECK(s.rate_radps == 1.0);

  // 8 arrives late (stamp later, sequence behind): out of order.
  s = sentinel();
  CHECK(dec.on_frame(rate_frame(3, t += 100, 8), &s) == Status::kWouldBlock);
  CHECK(dec.last_fault() == cg::Fault::kOutOfOrder);
  CHECK(dec.stats().out_of_order == 1);
  CHECK(untouched(s));

  // 9 -> 10 fine; 10 -> 13 two missing.
  REQUIRE(dec.on_frame(rate_frame(4, t += kP, 10), &s) == Status::kOk);
  CHECK(dec.last_fault() == cg::Fault::kNone);
  REQUIRE(dec.on_frame(rate_frame(4, t += 3 * kP, 13), &s) == Status::kOk);
  CHECK(dec.stats().missing == 3);

  // A sequence that advanced but a stamp that went back: out of order by stamp.
  CHECK(dec.on_frame(rate_frame(4, t - 50, 14), &s) == Status::kWouldBlock);
  CHECK(dec.last_fault() == cg::Fault::kOutOfOrder);
  CHECK(dec.stats().out_of_order == 2);
  CHECK(dec.stats().samples == 4);
}

TEST_CASE("sequence wrap 255 -> 0 -> 1 is not a fault; 254 -> 1 counts two missing") {
  cg::GyroDecoder dec(seq_config());
  YawRateSample s;
  uint64_t t = kT0;
  const int seqs[] = {253, 254, 255, 0, 1, 2};
  for (int q : seqs) {
    CAPTURE(q);
    REQUIRE(dec.on_frame(rate_frame(q % 7, t += kP, q), &s) == Status::kOk);
    CHECK(dec.last_fault() == cg::Fault::kNone);
  }
  const cg::GyroStats& st = dec.stats();
  CHECK(st.samples == 6);
  CHECK(st.missing == 0);
  CHECK(st.duplicates == 0);
  CHECK(st.out_of_order == 0);

  cg::GyroDecoder dec2(seq_config());
  REQUIRE(dec2.on_frame(rate_frame(0, t, 254), &s) == Status::kOk);
  REQUIRE(dec2.on_frame(rate_frame(0, t + 3 * kP, 1), &s) == Status::kOk);
  CHECK(dec2.stats().missing == 2);
  CHECK(dec2.last_fault() == cg::Fault::kMissing);
  // 1 -> 200 is a step of 199: behind by 57, a frame from the past.
  CHECK(dec2.on_frame(rate_frame(0, t + 4 * kP, 200), &s) == Status::kWouldBlock);
  CHECK(dec2.last_fault() == cg::Fault::kOutOfOrder);
}

TEST_CASE("expected_period_us without a sequence byte: time gaps count missing frames") {
  cg::Config c = exact_config();
  c.expected_period_us = kP;
  cg::GyroDecoder dec(c);
  YawRateSample s;
  REQUIRE(dec.on_frame(rate_frame(1, kT0), &s) == Status::kOk);
  REQUIRE(dec.on_frame(rate_frame(1, kT0 + 14999), &s) == Status::kOk);  // < 1.5 periods
  CHECK(dec.stats().missing == 0);
  CHECK(dec.last_fault() == cg::Fault::kNone);
  // 35 ms after the last: frames due at +10, +20, +30 ms never came.
  REQUIRE(dec.on_frame(rate_frame(2, kT0 + 14999 + 35000), &s) == Status::kOk);
  CHECK(dec.stats().missing == 3);
  CHECK(dec.last_fault() == cg::Fault::kMissing);
  CHECK(s.rate_radps == 1.0);

  SUBCASE("a refusal beats kMissing in last_fault(), the missing frames are still counted") {
    CHECK(dec.on_frame(rate_frame(32767, kT0 + 14999 + 35000 + 20000), &s) == Status::kWouldBlock);
    CHECK(dec.last_fault() == cg::Fault::kSaturated);
    CHECK(dec.stats().missing == 4);
    CHECK(dec.stats().saturated == 1);
  }
  SUBCASE("period 0 counts nothing") {
    cg::GyroDecoder unknown(exact_config());
    REQUIRE(unknown.on_frame(rate_frame(1, kT0), &s) == Status::kOk);
    REQUIRE(unknown.on_frame(rate_frame(1, kT0 + 90000), &s) == Status::kOk);
    CHECK(unknown.stats().missing == 0);
  }
}

TEST_CASE(
    "latency_us: samples stamped that much before their frame; order and staleness by receipt") {
  cg::Config c = exact_config();
  c.latency_us = 8000;
  const char* why = nullptr;
  REQUIRE(cg::GyroDecoder::validate(c, &why) == Status::kOk);
  cg::GyroDecoder dec(c);
  YawRateSample s = sentinel();
  REQUIRE(dec.on_frame(rate_frame(2, kT0), &s) == Status::kOk);
  CHECK(s.stamp_us == kT0 - 8000);
  CHECK(s.rate_radps == 1.0);
  REQUIRE(dec.on_frame(rate_frame(4, kT0 + kP), &s) == Status::kOk);
  CHECK(s.stamp_us == kT0 + kP - 8000);
  // Order is judged on the receive stamps: an equal one is still refused.
  s = sentinel();
  CHECK(dec.on_frame(rate_frame(6, kT0 + kP), &s) != Status::kOk);
  CHECK(s.stamp_us == 4242);
  CHECK(dec.stats().same_stamp == 1);
  // Staleness runs on receipt too: 100 ms after the last frame arrived, not after its stamp.
  CHECK(dec.check(kT0 + kP + 100000) == Status::kOk);
  CHECK(dec.check(kT0 + kP + 100001) == Status::kStale);
  // Received within the latency of the clock's zero: stamped 0.
  cg::GyroDecoder early(c);
  REQUIRE(early.on_frame(rate_frame(2, 5000), &s) == Status::kOk);
  CHECK(s.stamp_us == 0);
  // More than 0.5 s is refused by validate().
  c.latency_us = cg::kMaxLatencyUs + 1;
  CHECK(cg::GyroDecoder::validate(c, &why) == Status::kInvalidArgument);
  CHECK(std::string(why).find("latency_us") != std::string::npos);
  c.latency_us = cg::kMaxLatencyUs;
  CHECK(cg::GyroDecoder::validate(c, &why) == Status::kOk);
}

TEST_CASE("staleness by check() alone; a returning sensor is healthy again") {
  cg::GyroDecoder dec(seq_config());  // stale after 100 ms
  YawRateSample s;
  CHECK(dec.check(kT0) == Status::kOk);  // starts the time base
  CHECK_FALSE(dec.healthy());            // nothing seen yet
  REQUIRE(dec.on_frame(rate_frame(2, kT0 + 1000, 10), &s) == Status::kOk);
  CHECK(dec.healthy());
  CHECK(dec.check(kT0 + 1000 + 100000) == Status::kOk);  // exactly the timeout: not yet
  CHECK(dec.last_fault() == cg::Fault::kNone);
  CHECK(dec.check(kT0 + 1000 + 100001) == Status::kStale);
  CHECK(dec.last_fault() == cg::Fault::kStale);
  CHECK(dec.stale());
  CHECK_FALSE(dec.healthy());
  CHECK(dec.stats().stale_events == 1);
  CHECK(dec.check(kT0 + 500000) == Status::kStale);  // still stale, one event
  CHECK(dec.last_fault() == cg::Fault::kNone);
  CHECK(dec.stats().stale_events == 1);
  // Back after the silence: the sequence reference is forgotten (no step-back refusal, no
  // missing frames for the gap), the sample is emitted and the decoder healthy.
  REQUIRE(dec.on_frame(rate_frame(4, kT0 + 600000, 200), &s) == Status::kOk);
  CHECK(s.rate_radps == 2.0);
  CHECK(dec.healthy());
  CHECK(dec.check(kT0 + 600001) == Status::kOk);
  CHECK(dec.stats().missing == 0);
  CHECK(dec.stats().out_of_order == 0);
}

TEST_CASE("a sensor that never talks goes stale; only refused readings also go stale") {
  cg::GyroDecoder dec(exact_config());
  CHECK(dec.check(kT0) == Status::kOk);
  CHECK(dec.check(kT0 + 100001) == Status::kStale);
  CHECK(dec.stats().stale_events == 1);

  cg::GyroDecoder sat(exact_config());
  YawRateSample s;
  REQUIRE(sat.on_frame(rate_frame(1, kT0), &s) == Status::kOk);
  for (uint64_t t = kT0 + kP; t <= kT0 + 120000; t += kP) {
    CHECK(sat.on_frame(rate_frame(32767, t), &s) == Status::kWouldBlock);
  }
  CHECK(sat.stale());
  CHECK(sat.stats().stale_events == 1);
  CHECK(sat.stats().saturated == 12);

  cg::Config off = exact_config();
  off.stale_timeout_us = 0;
  cg::GyroDecoder never(off);
  CHECK(never.check(kT0) == Status::kOk);
  CHECK(never.check(kT0 + 1000000000) == Status::kOk);
  CHECK(never.stats().stale_events == 0);
}

TEST_CASE("heartbeat: not operational or silent means dead; boot-up forgets the sequence") {
  cg::Config c = seq_config();
  c.node_id = 5;
  c.heartbeat_timeout_us = 200000;
  c.stale_timeout_us = 0;
  cg::GyroDecoder dec(c);
  YawRateSample s = sentinel();
  // Heartbeat required: a TPDO before the first heartbeat is not trusted.
  CHECK(dec.on_frame(rate_frame(1, kT0, 1), &s) == Status::kWouldBlock);
  CHECK(dec.last_fault() == cg::Fault::kDeadNode);
  CHECK(dec.stats().untrusted == 1);
  CHECK(untouched(s));
  CHECK(dec.on_frame(heartbeat(5, 0x05, kT0 + 100), &s) == Status::kWouldBlock);
  CHECK(dec.nmt() == cg::NmtState::kOperational);
  CHECK(dec.stats().heartbeats == 1);
  REQUIRE(dec.on_frame(rate_frame(1, kT0 + 200, 1), &s) == Status::kOk);
  CHECK(dec.healthy());

  // Toggle bit set, still operational.
  CHECK(dec.on_frame(heartbeat(5, 0x85, kT0 + 1000), &s) == Status::kWouldBlock);
  CHECK_FALSE(dec.dead());

  // Pre-operational: dead at once, its TPDOs dropped.
  CHECK(dec.on_frame(heartbeat(5, 0x7F, kT0 + 2000), &s) == Status::kWouldBlock);
  CHECK(dec.dead());
  CHECK(dec.last_fault() == cg::Fault::kDeadNode);
  CHECK(dec.stats().dead_events == 1);
  CHECK(dec.check(kT0 + 2001) == Status::kStale);
  CHECK(dec.on_frame(rate_frame(1, kT0 + 3000, 2), &s) == Status::kWouldBlock);
  CHECK(dec.stats().untrusted == 2);

  // Operational again: trusted again, the sequence restarts from whatever comes.
  CHECK(dec.on_frame(heartbeat(5, 0x05, kT0 + 4000), &s) == Status::kWouldBlock);
  CHECK_FALSE(dec.dead());
  REQUIRE(dec.on_frame(rate_frame(1, kT0 + 5000, 100), &s) == Status::kOk);
  CHECK(dec.stats().out_of_order == 0);

  // Silent heartbeat: dead by time alone.
  CHECK(dec.check(kT0 + 4000 + 200000) == Status::kOk);
  CHECK(dec.check(kT0 + 4000 + 200001) == Status::kStale);
  CHECK(dec.stats().dead_events == 2);

  // Boot-up: counted; the node is not operational yet, and its restarted counter is accepted
  // once it is.
  CHECK(dec.on_frame(heartbeat(5, 0x00, kT0 + 300000), &s) == Status::kWouldBlock);
  CHECK(dec.last_fault() == cg::Fault::kBootUp);
  CHECK(dec.stats().boot_ups == 1);
  CHECK(dec.nmt() == cg::NmtState::kBootUp);
  CHECK(dec.dead());
  CHECK(dec.on_frame(heartbeat(5, 0x05, kT0 + 300100), &s) == Status::kWouldBlock);
  REQUIRE(dec.on_frame(rate_frame(1, kT0 + 300200, 0), &s) == Status::kOk);  // 100 -> 0
  CHECK(dec.last_fault() == cg::Fault::kNone);

  // Malformed heartbeats.
  CanFrame bad = heartbeat(5, 0x05, kT0 + 300300);
  bad.dlc = 2;
  CHECK(dec.on_frame(bad, &s) == Status::kMalformed);
  CHECK(dec.on_frame(heartbeat(5, 0x03, kT0 + 300400), &s) == Status::kMalformed);
  CHECK(dec.last_fault() == cg::Fault::kMalformed);
  CHECK(dec.stats().malformed == 2);
  // Another node's heartbeat is not ours.
  CHECK(dec.on_frame(heartbeat(6, 0x7F, kT0 + 300500), &s) == Status::kWouldBlock);
  CHECK(dec.last_fault() == cg::Fault::kIgnored);
  CHECK_FALSE(dec.dead());

  SUBCASE("node_id 0: heartbeats are not listened to") {
    cg::Config n = exact_config();
    n.node_id = 0;
    cg::GyroDecoder none(n);
    CHECK(none.on_frame(heartbeat(5, 0x7F, kT0), &s) == Status::kWouldBlock);
    CHECK(none.stats().ignored == 1);
    CHECK(none.stats().heartbeats == 0);
    CHECK_FALSE(none.dead());
  }
}

TEST_CASE("reset() forgets the references and keeps the stats") {
  cg::GyroDecoder dec(seq_config());
  YawRateSample s;
  REQUIRE(dec.on_frame(rate_frame(2, kT0 + 5000, 50), &s) == Status::kOk);
  CHECK(dec.on_frame(rate_frame(2, kT0 + 6000, 50), &s) == Status::kWouldBlock);
  CHECK(dec.stats().duplicates == 1);
  dec.reset();
  CHECK(dec.last_fault() == cg::Fault::kNone);
  CHECK_FALSE(dec.healthy());
  CHECK(dec.stats().samples == 1);
  CHECK(dec.stats().duplicates == 1);
  // Earlier stamp and the same sequence byte: a new start, accepted.
  REQUIRE(dec.on_frame(rate_frame(3, kT0 + 4000, 50), &s) == Status::kOk);
  CHECK(s.stamp_us == kT0 + 4000);
  CHECK(s.rate_radps == 1.5);
  CHECK(dec.stats().samples == 2);
}

TEST_CASE("to_string names every fault") {
  CHECK(std::string(cg::to_string(cg::Fault::kNone)) == "none");
  CHECK(std::string(cg::to_string(cg::Fault::kSameStamp)) == "same_stamp");
  CHECK(std::string(cg::to_string(cg::Fault::kSaturated)) == "saturated");
  CHECK(std::string(cg::to_string(cg::Fault::kImplausible)) == "implausible");
  CHECK(std::string(cg::to_string(cg::Fault::kDeadNode)) == "dead_node");
  CHECK(std::string(cg::to_string(cg::Fault::kBusError)) == "bus_error");
  for (int f = 0; f <= static_cast<int>(cg::Fault::kBusError); ++f) {
    CHECK(std::string(cg::to_string(static_cast<cg::Fault>(f))) != "unknown");
  }
}
