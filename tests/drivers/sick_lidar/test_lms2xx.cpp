// LMS2xx serial protocol: CRC vectors, command encoders, framer robustness, 0xB0 decoding.
#include <doctest/doctest.h>

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "sick_fakes.hpp"
#include "sick_lidar/lms2xx.hpp"
#include "units/angle.hpp"

using namespace poleslam;
using namespace poleslam::drivers::sick;

namespace {

std::vector<uint8_t> reply(uint8_t cmd, const std::vector<uint8_t>& data, uint8_t status = 0) {
  std::vector<uint8_t> out(data.size() + 16);
  out.resize(
      encode_lms2xx_reply(0x80, cmd, data.data(), data.size(), status, out.data(), out.size()));
  return out;
}

std::vector<uint8_t> b0_data(const std::vector<uint16_t>& values, uint16_t unit_bits) {
  std::vector<uint8_t> d;
  const uint16_t header = static_cast<uint16_t>(values.size() | (unit_bits << 14));
  d.push_back(static_cast<uint8_t>(header));
  d.push_back(static_cast<uint8_t>(header >> 8));
  for (uint16_t v : values) {
    d.push_back(static_cast<uint8_t>(v));
    d.push_back(static_cast<uint8_t>(v >> 8));
  }
  return d;
}

test::FrameCounts feed_split(Lms2xxFramer& f, const std::vector<uint8_t>& bytes,
                             std::vector<size_t> cuts) {
  test::FrameCounts c;
  const size_t left = test::feed_pieces(f, bytes, std::move(cuts), [&c](FrameEvent ev) {
    if (ev == FrameEvent::kTelegram) ++c.telegrams;
    if (ev == FrameEvent::kRejected) ++c.rejected;
    if (ev == FrameEvent::kAck) ++c.acks;
    if (ev == FrameEvent::kNak) ++c.naks;
  });
  CHECK(left == 0);
  return c;
}

std::vector<uint16_t> ramp_values(size_t n) {
  // Distances chosen so no byte pair reads as "02 80" (a false telegram start): no 0x02 bytes.
  std::vector<uint16_t> v(n);
  for (size_t i = 0; i < n; ++i) v[i] = static_cast<uint16_t>(1000 + 4 * i);
  for (auto& x : v)
    if ((x & 0xFF) == 0x02 || (x >> 8) == 0x02) x = 0x0505;
  return v;
}

}  // namespace

TEST_CASE("lms2xx CRC matches SICK's test vectors") {
  const uint8_t status_req[] = {0x02, 0x00, 0x01, 0x00, 0x31};
  const uint16_t c1 = lms2xx_crc16(status_req, sizeof(status_req));
  CHECK((c1 & 0xFF) == 0x15);
  CHECK((c1 >> 8) == 0x12);
  const uint8_t start[] = {0x02, 0x00, 0x02, 0x00, 0x20, 0x24};
  const uint16_t c2 = lms2xx_crc16(start, sizeof(start));
  CHECK((c2 & 0xFF) == 0x34);
  CHECK((c2 >> 8) == 0x08);
  CHECK(lms2xx_crc16(nullptr, 0) == 0);
}

TEST_CASE("lms2xx command encoders produce the documented bytes") {
  uint8_t out[16];
  REQUIRE(encode_lms2xx_status_request(out, sizeof(out)) == 7);
  const std::vector<uint8_t> sr(out, out + 7);
  CHECK(sr == std::vector<uint8_t>{0x02, 0x00, 0x01, 0x00, 0x31, 0x15, 0x12});
  REQUIRE(encode_lms2xx_mode(kLmsModeContinuousAll, out, sizeof(out)) == 8);
  const std::vector<uint8_t> st(out, out + 8);
  CHECK(st == std::vector<uint8_t>{0x02, 0x00, 0x02, 0x00, 0x20, 0x24, 0x34, 0x08});
  CHECK(encode_lms2xx_mode(kLmsModeContinuousAll, out, 7) == 0);  // too small: nothing
  uint8_t mode = 0;
  CHECK(lms2xx_baud_mode(9600, &mode) == hal::Status::kOk);
  CHECK(mode == 0x42);
  CHECK(lms2xx_baud_mode(19200, &mode) == hal::Status::kOk);
  CHECK(mode == 0x41);
  CHECK(lms2xx_baud_mode(38400, &mode) == hal::Status::kOk);
  CHECK(mode == 0x40);
  CHECK(lms2xx_baud_mode(500000, &mode) == hal::Status::kOk);
  CHECK(mode == 0x48);
  CHECK(lms2xx_baud_mode(115200, &mode) == hal::Status::kInvalidArgument);
  REQUIRE(encode_lms2xx_request_scan(out, sizeof(out)) == 8);
  CHECK(out[4] == 0x30);
  CHECK(out[5] == 0x01);
}

TEST_CASE("lms2xx framer: every split, garbage, ACK/NAK, bad CRC, truncation") {
  const std::vector<uint8_t> tel = reply(kLmsReplyValues, b0_data(ramp_values(181), 1));
  std::vector<uint8_t> stream = {kLmsAck};
  stream.insert(stream.end(), tel.begin(), tel.end());

  SUBCASE("split at every offset") {
    for (size_t cut = 0; cut <= stream.size(); ++cut) {
      Lms2xxFramer f;
      const auto c = feed_split(f, stream, {cut});
      CHECK(c.telegrams == 1);
      CHECK(c.acks == 1);
      CHECK(c.rejected == 0);
      CHECK(f.stats().bytes_discarded == 0);
    }
  }
  SUBCASE("byte by byte, with garbage before and a NAK") {
    std::vector<uint8_t> g = {0x11, 0x99, 0xFF, 0x00, 0x80, 0x41};
    g.push_back(kLmsNak);
    g.insert(g.end(), stream.begin(), stream.end());
    std::vector<size_t> cuts;
    for (size_t i = 1; i < g.size(); ++i) cuts.push_back(i);
    Lms2xxFramer f;
    const auto c = feed_split(f, g, cuts);
    CHECK(c.telegrams == 1);
    CHECK(c.naks == 1);
    CHECK(c.acks == 1);
    CHECK(f.stats().bytes_discarded == 6);
  }
  SUBCASE("flipped CRC byte is rejected, the next telegram is still found") {
    REQUIRE(tel.size() == 4 + 1 + 2 + 2 * 181 + 1 + 2);
    std::vector<uint8_t> bad = tel;
    bad[tel.size() - 1] = static_cast<uint8_t>(bad[tel.size() - 1] ^ 0x01);
    std::vector<uint8_t> two = bad;
    two.insert(two.end(), tel.begin(), tel.end());
    Lms2xxFramer f;
    const auto c = feed_split(f, two, {});
    CHECK(c.telegrams == 1);
    CHECK(c.rejected == 1);
    CHECK(f.stats().rejected == 1);
    // Inside the rejected bytes, lone 0x06 / 0x15 bytes surface as ACK / NAK events; every
    // other byte of the bad telegram is counted as discarded.
    CHECK(f.stats().bytes_discarded + static_cast<uint64_t>(c.acks + c.naks) == bad.size());
  }
  SUBCASE("truncated telegram followed by a whole one") {
    for (size_t keep : {1u, 4u, 5u, 100u, 300u}) {
      std::vector<uint8_t> s(tel.begin(), tel.begin() + static_cast<long>(keep));
      s.insert(s.end(), tel.begin(), tel.end());
      Lms2xxFramer f;
      const auto c = feed_split(f, s, {keep / 2});
      CHECK(c.telegrams == 1);
      CHECK(c.rejected <= 1);
    }
  }
  SUBCASE("oversized length field is skipped") {
    std::vector<uint8_t> s = {0x02, 0x80, 0xFF, 0x7F, 0xB0};
    s.insert(s.end(), tel.begin(), tel.end());
    Lms2xxFramer f;
    const auto c = feed_split(f, s, {2});
    CHECK(c.telegrams == 1);
    CHECK(f.stats().oversize == 1);
  }
  SUBCASE("host telegrams are not taken for replies, and vice versa") {
    uint8_t cmd[16];
    const size_t n = encode_lms2xx_status_request(cmd, sizeof(cmd));
    std::vector<uint8_t> s(cmd, cmd + n);
    Lms2xxFramer host_side(true);
    CHECK(feed_split(host_side, s, {}).telegrams == 0);
    Lms2xxFramer device_side(false);
    CHECK(feed_split(device_side, s, {}).telegrams == 1);
    Lms2xxFramer device_side2(false);
    CHECK(feed_split(device_side2, tel, {}).telegrams == 0);
  }
}

TEST_CASE("lms2xx parse splits a reply into command, data and status") {
  const std::vector<uint8_t> tel = reply(kLmsReplyModeSelect, {0x00}, 0x10);
  Lms2xxTelegram t;
  REQUIRE(parse_lms2xx({tel.data(), tel.size()}, true, &t) == hal::Status::kOk);
  CHECK(t.command == kLmsReplyModeSelect);
  CHECK(t.data_len == 1);
  CHECK(t.data[0] == 0x00);
  CHECK(t.status == 0x10);
  std::vector<uint8_t> bad = tel;
  bad[5] ^= 0x20;
  CHECK(parse_lms2xx({bad.data(), bad.size()}, true, &t) == hal::Status::kBadChecksum);
  CHECK(parse_lms2xx({tel.data(), 5}, true, &t) == hal::Status::kMalformed);
}

TEST_CASE("lms2xx 0xB0 decoding: units, special values, reflector bits, angles") {
  static hal::ScanFrame f;
  std::vector<uint16_t> v(361, 1500);
  v[0] = 0x1FFF;         // over range
  v[1] = 0x1FFE;         // dazzled
  v[2] = 0x1FFD;         // operation overflow -> invalid
  v[3] = 0x1FFB;         // S/N too small -> invalid
  v[4] = 0x1FF7;         // above maximum -> over range
  v[5] = 0;              // no value
  v[6] = 0x2000 | 2345;  // reflector bit
  v[7] = 0xE000 | 777;   // bits 13-15 all set
  v[8] = 0x1FF6;         // largest real distance
  const std::vector<uint8_t> mm = b0_data(v, 1);
  Lms2xxDecodeOptions opt;
  opt.upper_bits = Lms2xxUpperBits::kReflectorBit;
  REQUIRE(decode_lms2xx_scan(mm.data(), mm.size(), opt, &f) == hal::Status::kOk);
  CHECK(f.beam_count == 361);
  CHECK(f.step_rad == doctest::Approx(0.5 * poleslam::units::kPi / 180.0).epsilon(1e-6));
  CHECK(f.start_angle_rad == doctest::Approx(-poleslam::units::kPi / 2).epsilon(1e-6));
  CHECK(f.flags[0] == hal::kBeamOverRange);
  CHECK(f.flags[1] == hal::kBeamDazzled);
  CHECK(f.flags[2] == hal::kBeamInvalid);
  CHECK(f.flags[3] == hal::kBeamInvalid);
  CHECK(f.flags[4] == hal::kBeamOverRange);
  CHECK(f.flags[5] == hal::kBeamInvalid);
  CHECK(f.flags[6] == (hal::kBeamValid | hal::kBeamReflective));
  CHECK(f.range_m[6] == doctest::Approx(2.345));
  CHECK(f.flags[7] == (hal::kBeamValid | hal::kBeamReflective));
  CHECK(f.range_m[7] == doctest::Approx(0.777));
  CHECK(f.flags[8] == hal::kBeamValid);
  CHECK(f.range_m[8] == doctest::Approx(8.182));
  CHECK(f.flags[100] == hal::kBeamValid);
  CHECK(f.range_m[100] == doctest::Approx(1.5));

  SUBCASE("cm unit") {
    const std::vector<uint8_t> cm = b0_data(v, 0);
    REQUIRE(decode_lms2xx_scan(cm.data(), cm.size(), opt, &f) == hal::Status::kOk);
    CHECK(f.range_m[100] == doctest::Approx(15.0));
  }
  SUBCASE("fields + dazzle mode: bit 15 is dazzle, no reflectors") {
    opt.upper_bits = Lms2xxUpperBits::kFieldsDazzle;
    REQUIRE(decode_lms2xx_scan(mm.data(), mm.size(), opt, &f) == hal::Status::kOk);
    CHECK(f.flags[6] == hal::kBeamValid);
    CHECK(f.flags[7] == (hal::kBeamValid | hal::kBeamDazzled));
  }
  SUBCASE("reflectivity levels") {
    opt.upper_bits = Lms2xxUpperBits::kReflectorLevels;
    opt.reflector_min_level = 4;
    REQUIRE(decode_lms2xx_scan(mm.data(), mm.size(), opt, &f) == hal::Status::kOk);
    CHECK(f.has_rssi);
    CHECK(f.rssi[6] == 1);
    CHECK(f.flags[6] == hal::kBeamValid);
    CHECK(f.rssi[7] == 7);
    CHECK(f.flags[7] == (hal::kBeamValid | hal::kBeamReflective));
  }
  SUBCASE("100 degree field at 0.25 deg and 1 deg") {
    std::vector<uint16_t> w(401, 1000);
    const auto d = b0_data(w, 1);
    REQUIRE(decode_lms2xx_scan(d.data(), d.size(), opt, &f) == hal::Status::kOk);
    CHECK(f.start_angle_rad == doctest::Approx(-50.0 * poleslam::units::kPi / 180.0).epsilon(1e-6));
    CHECK(f.step_rad == doctest::Approx(0.25 * poleslam::units::kPi / 180.0).epsilon(1e-6));
    std::vector<uint16_t> w2(181, 1000);
    const auto d2 = b0_data(w2, 1);
    REQUIRE(decode_lms2xx_scan(d2.data(), d2.size(), opt, &f) == hal::Status::kOk);
    CHECK(f.step_rad == doctest::Approx(poleslam::units::kPi / 180.0).epsilon(1e-6));
  }
  SUBCASE("malformed data") {
    CHECK(decode_lms2xx_scan(mm.data(), mm.size() - 1, opt, &f) == hal::Status::kMalformed);
    CHECK(decode_lms2xx_scan(mm.data(), 1, opt, &f) == hal::Status::kMalformed);
    auto bad_unit = b0_data(v, 2);
    CHECK(decode_lms2xx_scan(bad_unit.data(), bad_unit.size(), opt, &f) == hal::Status::kMalformed);
    auto zero = b0_data({}, 1);
    CHECK(decode_lms2xx_scan(zero.data(), zero.size(), opt, &f) == hal::Status::kMalformed);
  }
}

TEST_CASE("lms2xx status reply") {
  std::vector<uint8_t> d = {'V', '0', '2', '.', '1', '0', ' ', 0x25, 0x00, 1, 2, 3};
  Lms2xxStatus s;
  REQUIRE(decode_lms2xx_status(d.data(), d.size(), &s) == hal::Status::kOk);
  CHECK(std::string(s.software_version) == "V02.10 ");
  CHECK(s.operating_mode == 0x25);
  CHECK(decode_lms2xx_status(d.data(), 8, &s) == hal::Status::kMalformed);
}
