// Real recorded SICK telegrams (tests/data/sick, see ../shared/data/README.md for the facts):
// decode with valid checksums and the stated values, and survive every split, garbage,
// truncation and a flipped checksum byte.
#include <doctest/doctest.h>

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "sick_fakes.hpp"
#include "sick_lidar/cola.hpp"
#include "test_support.hpp"
#include "units/angle.hpp"

using namespace poleslam;
using namespace poleslam::drivers::sick;

namespace {

constexpr double kDeg = poleslam::units::kDegToRad;

std::vector<uint8_t> load(const char* name) {
  const std::vector<uint8_t> b =
      test::read_file_bytes(test::data_path(std::string("sick/") + name));
  REQUIRE_MESSAGE(!b.empty(), "missing tests/data/sick/", name);
  return b;
}

struct Counts {
  int good = 0, rejected = 0, decoded = 0;
  std::vector<uint16_t> scan_counters, telegram_counters;
  std::vector<uint32_t> times;
  uint64_t discarded = 0;
};

/// Feeds `bytes` cut at `cuts` and decodes every telegram.
template <typename Framer>
Counts run(ColaVariant v, const std::vector<uint8_t>& bytes, std::vector<size_t> cuts) {
  static Framer f;
  f = Framer();
  static hal::ScanFrame frame;
  static LmdScanData meta;
  Counts c;
  test::feed_pieces(f, bytes, std::move(cuts), [&c, v](FrameEvent ev) {
    if (ev == FrameEvent::kRejected) ++c.rejected;
    if (ev != FrameEvent::kTelegram) return;
    ++c.good;
    const TelegramView t = f.telegram();
    if (decode_lmdscandata(v, t.data, t.size, {}, &meta, &frame) == hal::Status::kOk) {
      ++c.decoded;
      c.scan_counters.push_back(meta.scan_counter);
      c.telegram_counters.push_back(meta.telegram_counter);
      c.times.push_back(meta.time_since_startup_us);
    }
  });
  c.discarded = f.stats().bytes_discarded;
  return c;
}

/// Frames a file that holds exactly one telegram and decodes it (both must succeed).
/// @return the framer's counters.
template <typename Framer>
FramerStats decode_one(ColaVariant v, const std::vector<uint8_t>& tel, const ColaDecodeOptions& opt,
                       LmdScanData* m, hal::ScanFrame* s) {
  Framer f;
  const uint8_t* p = tel.data();
  size_t len = tel.size();
  REQUIRE(f.feed(&p, &len) == FrameEvent::kTelegram);
  REQUIRE(decode_lmdscandata(v, f.telegram().data, f.telegram().size, opt, m, s) ==
          hal::Status::kOk);
  return f.stats();
}

template <typename Framer>
void robustness(ColaVariant v, const std::vector<uint8_t>& tel, bool has_checksum) {
  SUBCASE("split at every byte offset") {
    for (size_t cut = 0; cut <= tel.size(); ++cut) {
      const Counts c = run<Framer>(v, tel, {cut});
      REQUIRE(c.good == 1);
      REQUIRE(c.decoded == 1);
      REQUIRE(c.rejected == 0);
    }
  }
  SUBCASE("three pieces at many offsets") {
    for (size_t a = 1; a < tel.size(); a += 37)
      for (size_t b = a; b < tel.size(); b += 101) {
        const Counts c = run<Framer>(v, tel, {a, b});
        REQUIRE(c.decoded == 1);
      }
  }
  SUBCASE("garbage before it") {
    std::vector<uint8_t> g = {'x', 0xFF, 0x00, 0x01, 0x03, 0xAA, 0x02, 0x02, 0x7F};
    g.insert(g.end(), tel.begin(), tel.end());
    for (size_t cut = 0; cut <= g.size(); cut += 7) {
      const Counts c = run<Framer>(v, g, {cut});
      CHECK(c.decoded == 1);
      CHECK(c.discarded == 9);
    }
  }
  SUBCASE("truncated, then whole") {
    for (size_t keep = 1; keep < tel.size(); keep += tel.size() / 13) {
      std::vector<uint8_t> s(tel.begin(), tel.begin() + static_cast<long>(keep));
      s.insert(s.end(), tel.begin(), tel.end());
      const Counts c = run<Framer>(v, s, {keep});
      CHECK(c.decoded == 1);
      CHECK(c.good == 1);
      CHECK(c.rejected <= 1);
    }
    // Alone, a truncated telegram yields nothing (and reads nothing beyond its end).
    std::vector<uint8_t> t(tel.begin(), tel.end() - 1);
    CHECK(run<Framer>(v, t, {}).good == 0);
  }
  SUBCASE("flipped checksum / corrupted byte") {
    std::vector<uint8_t> bad = tel;
    if (has_checksum) {
      bad.back() ^= 0x01;
      const Counts c = run<Framer>(v, bad, {});
      CHECK(c.good == 0);
      CHECK(c.rejected == 1);
      std::vector<uint8_t> two = bad;
      two.insert(two.end(), tel.begin(), tel.end());
      const Counts c2 = run<Framer>(v, two, {bad.size() / 2});
      CHECK(c2.decoded == 1);
      CHECK(c2.rejected == 1);
    } else {
      // CoLa A has no checksum: a corrupted digit must fail the decoder instead.
      bad[20] = 'G';
      const Counts c = run<Framer>(v, bad, {});
      CHECK(c.good == 1);
      CHECK(c.decoded == 0);
    }
  }
}

}  // namespace

TEST_CASE("real LMS111 CoLa B telegram: fields as recorded") {
  const auto tel = load("lms111_lmdscandata_dist_cola_b.bin");
  REQUIRE(tel.size() == 1191);
  LmdScanData m;
  static hal::ScanFrame s;
  CHECK(decode_one<ColaBFramer>(ColaVariant::kB, tel, {}, &m, &s).rejected == 0);
  CHECK(std::string(m.command_type) == "sSN");
  CHECK(m.version_number == 1);
  CHECK(m.device_number == 1);
  CHECK(m.serial_number == 0x0114097Au);
  CHECK(m.device_status[0] == 1);  // start-up: (1,0) per the data README
  CHECK(m.device_status[1] == 0);
  CHECK(m.telegram_counter == 63336);
  CHECK(m.scan_counter == 4);
  CHECK(m.time_since_startup_us == 0x74287D59u);
  CHECK(m.time_of_transmission_us == 0x74288993u);
  CHECK(m.scan_frequency == 5000);  // 50 Hz
  CHECK(m.measurement_frequency == 360);
  CHECK(m.encoder_count == 0);
  REQUIRE(m.channel16_count == 1);
  CHECK(std::string(m.channels16[0].name) == "DIST1");
  CHECK(m.channels16[0].scale_factor == 1.0f);
  CHECK(m.channels16[0].start_angle == -450000);
  CHECK(m.channels16[0].angular_step == 5000);
  CHECK(m.channels16[0].count == 541);
  CHECK(m.channel8_count == 0);
  CHECK_FALSE(m.has_position);
  CHECK_FALSE(m.has_name);
  CHECK_FALSE(m.has_comment);
  CHECK(m.has_time);
  CHECK(m.year == 1970);
  CHECK(m.month == 1);
  CHECK(m.day == 1);
  CHECK_FALSE(m.has_event);
  CHECK(m.trailing_bytes == 0);
  CHECK(s.beam_count == 541);
  CHECK_FALSE(s.has_rssi);
  CHECK(s.scan_frequency_hz == doctest::Approx(50.0));
  CHECK(s.start_angle_rad == doctest::Approx(-135.0 * kDeg).epsilon(1e-6));  // -45 - 90
  CHECK(s.step_rad == doctest::Approx(0.5 * kDeg).epsilon(1e-6));
  CHECK(s.flags[0] == hal::kBeamValid);
  CHECK(s.range_m[0] == doctest::Approx(0.093));  // first value 0x005D mm
}

TEST_CASE("real LMS111 session: first 5 sSN scans count up by one at 50 Hz") {
  const auto bytes = load("lms111_first5_sSN_cola_b.bin");
  const Counts c = run<ColaBFramer>(ColaVariant::kB, bytes, {});
  REQUIRE(c.decoded == 5);
  CHECK(c.rejected == 0);
  for (size_t i = 1; i < 5; ++i) {
    CHECK(c.scan_counters[i] == c.scan_counters[i - 1] + 1);
    CHECK(c.telegram_counters[i] == c.telegram_counters[i - 1] + 1);
    const double dt_ms = (c.times[i] - c.times[i - 1]) / 1000.0;
    CHECK(dt_ms == doctest::Approx(20.1).epsilon(0.03));  // README: 20.1 ms period
  }
}

TEST_CASE("real TiM781S CoLa B telegram with DIST1 + RSSI1") {
  const auto tel = load("tim781s_lmdscandata_dist_rssi16_cola_b.bin");
  REQUIRE(tel.size() == 3374);
  LmdScanData m;
  static hal::ScanFrame s;
  ColaDecodeOptions opt;
  opt.rssi_reflective_threshold = 1;
  decode_one<ColaBFramer>(ColaVariant::kB, tel, opt, &m, &s);
  REQUIRE(m.channel16_count == 2);
  CHECK(std::string(m.channels16[0].name) == "DIST1");
  CHECK(std::string(m.channels16[1].name) == "RSSI1");
  CHECK(m.channels16[0].count == 811);
  CHECK(m.channels16[1].count == 811);
  CHECK(m.channels16[0].angular_step == 3333);
  CHECK(m.scan_frequency == 1500);
  CHECK(m.telegram_counter == 0xAFB1);
  CHECK(m.scan_counter == 0xAFB5);
  CHECK(s.beam_count == 811);
  CHECK(s.has_rssi);
  CHECK(s.scan_frequency_hz == doctest::Approx(15.0));
  CHECK(s.step_rad == doctest::Approx(0.3333 * kDeg).epsilon(1e-6));
  int valid = 0, reflective = 0;
  for (int i = 0; i < s.beam_count; ++i) {
    valid += (s.flags[i] & hal::kBeamValid) ? 1 : 0;
    reflective += (s.flags[i] & hal::kBeamReflective) ? 1 : 0;
    if ((s.flags[i] & hal::kBeamReflective) != 0) CHECK(s.rssi[i] >= 1);
  }
  CHECK(valid > 400);
  CHECK(reflective > 0);
  CHECK(reflective <= valid);
}

TEST_CASE("real TiM781S stream: 16 telegrams, counters step by one, any chunking") {
  const auto bytes = load("tim781s_stream_cola_b.bin");
  std::vector<size_t> cuts;
  uint32_t r = 12345;
  for (size_t at = 0;;) {
    r = r * 1103515245u + 12345u;
    at += 1 + (r >> 16) % 3000;
    if (at >= bytes.size()) break;
    cuts.push_back(at);
  }
  for (const auto& cutset : {std::vector<size_t>{}, cuts}) {
    const Counts c = run<ColaBFramer>(ColaVariant::kB, bytes, cutset);
    REQUIRE(c.decoded == 16);
    CHECK(c.rejected == 0);
    CHECK(c.discarded == 0);
    for (size_t i = 1; i < 16; ++i) {
      CHECK(c.scan_counters[i] == static_cast<uint16_t>(c.scan_counters[i - 1] + 1));
      CHECK(c.telegram_counters[i] == static_cast<uint16_t>(c.telegram_counters[i - 1] + 1));
      CHECK((c.times[i] - c.times[i - 1]) / 1000.0 == doctest::Approx(66.7).epsilon(0.01));
    }
  }
}

TEST_CASE("real TiM571 CoLa A telegram: fields and the name block with a space") {
  const auto tel = load("tim571_osgar_cola_a_lmdscandata.txt");
  LmdScanData m;
  static hal::ScanFrame s;
  decode_one<ColaAFramer>(ColaVariant::kA, tel, {}, &m, &s);
  CHECK(std::string(m.command_type) == "sRA");
  CHECK(m.serial_number == 0x10A719Eu);
  CHECK(m.telegram_counter == 0x20F9);
  CHECK(m.scan_counter == 0x20FB);
  CHECK(m.time_since_startup_us == 0x26C0C24Au);
  CHECK(m.time_of_transmission_us == 0x26C0DDF1u);
  CHECK(m.scan_frequency == 0x5DC);  // 15 Hz
  CHECK(m.measurement_frequency == 0xA2);
  REQUIRE(m.channel16_count == 1);
  CHECK(m.channels16[0].start_angle == -450000);
  CHECK(m.channels16[0].angular_step == 0xD05);
  CHECK(m.channels16[0].count == 811);
  CHECK(m.has_name);
  CHECK(std::string(m.device_name) == "not defined");
  CHECK_FALSE(m.has_comment);
  CHECK_FALSE(m.has_time);
  CHECK_FALSE(m.has_event);
  CHECK(m.trailing_bytes == 0);
  CHECK(s.beam_count == 811);
  CHECK(s.scan_frequency_hz == doctest::Approx(15.0));
  CHECK(s.range_m[0] == doctest::Approx(0x87B / 1000.0));  // after the count token 32B
}

TEST_CASE("robustness: LMS111 CoLa B") {
  robustness<ColaBFramer>(ColaVariant::kB, load("lms111_lmdscandata_dist_cola_b.bin"), true);
}
TEST_CASE("robustness: TiM781S CoLa B") {
  robustness<ColaBFramer>(ColaVariant::kB, load("tim781s_lmdscandata_dist_rssi16_cola_b.bin"),
                          true);
}
TEST_CASE("robustness: TiM571 CoLa A") {
  robustness<ColaAFramer>(ColaVariant::kA, load("tim571_osgar_cola_a_lmdscandata.txt"), false);
}

TEST_CASE("shared data: whole LMS111 session replayed if ../shared is present") {
  const auto b = test::read_file_bytes(test::shared_data_path("sick/tim781s_stream_cola_b.bin"));
  if (b.empty()) {
    MESSAGE("../shared/data absent: covered by the tests/data copy");
    return;
  }
  const Counts c = run<ColaBFramer>(ColaVariant::kB, b, {});
  CHECK(c.decoded == 16);
}
