// CanYawRateSensor (hal::YawRateSensor adapter) and GyroTapBus (one bus shared with the wheel
// encoder adapter) over the scripted fake bus and clock (tests/fakes).
#include <doctest/doctest.h>

#include <cstddef>
#include <cstdint>
#include <vector>

#include "can_encoder/can_wheel_encoder.hpp"
#include "can_gyro/can_gyro.hpp"
#include "fakes/fake_clock.hpp"
#include "fakes/scripted_can_bus.hpp"
#include "units/angle.hpp"

using poleslam::hal::CanBusState;
using poleslam::hal::CanFrame;
using poleslam::hal::Status;
using poleslam::hal::WheelIncrement;
using poleslam::hal::YawRateSample;
namespace cg = poleslam::drivers::can_gyro;
namespace ce = poleslam::drivers::can_encoder;
using poleslam::test::FakeClock;
using poleslam::test::ScriptedCanBus;
using poleslam::test::tpdo_frame;
using poleslam::units::kTwoPi;

namespace {

constexpr double kLsb = 1e-3;

cg::Config gyro_config() {
  cg::Config c;
  c.rate_lsb_radps = kLsb;
  c.stale_timeout_us = 100000;
  return c;
}

CanFrame gyro_frame(int16_t counts, uint64_t t) {
  CanFrame f;
  f.id = 0x185;
  f.dlc = 2;
  f.data[0] = static_cast<uint8_t>(static_cast<uint16_t>(counts));
  f.data[1] = static_cast<uint8_t>(static_cast<uint16_t>(counts) >> 8);
  f.stamp_us = t;
  return f;
}

}  // namespace

TEST_CASE("CanYawRateSensor: samples, timeouts, stale and recovery in simulated time") {
  FakeClock clock;
  ScriptedCanBus bus(clock);
  cg::CanYawRateSensor gyro(bus, clock, gyro_config());
  YawRateSample s;
  CHECK(gyro.poll(&s, 1000) == Status::kNotReady);
  REQUIRE(gyro.init(nullptr) == Status::kOk);
  CHECK(gyro.poll(nullptr, 1000) == Status::kInvalidArgument);

  const uint64_t t0 = clock.now_us();
  bus.push(gyro_frame(100, t0 + 1000));
  bus.push(tpdo_frame(1, 7, t0 + 5000));  // someone else's frame: skipped
  bus.push(gyro_frame(-250, t0 + 11000));
  bus.push(gyro_frame(0, t0 + 21000));
  REQUIRE(gyro.poll(&s, 50000) == Status::kOk);
  CHECK(s.stamp_us == t0 + 1000);
  CHECK(s.rate_radps == 100 * kLsb);
  REQUIRE(gyro.poll(&s, 50000) == Status::kOk);
  CHECK(s.stamp_us == t0 + 11000);
  CHECK(s.rate_radps == -250 * kLsb);
  REQUIRE(gyro.poll(&s, 50000) == Status::kOk);
  CHECK(s.rate_radps == 0.0);
  CHECK(gyro.stats().ignored == 1);
  CHECK(gyro.decoder().healthy());

  // Silence: timeouts until the stale timeout passed, then kStale (one event), and kStale at
  // each deadline while it lasts.
  CHECK(gyro.poll(&s, 20000) == Status::kTimeout);  // t0 + 41 ms
  CHECK(clock.now_us() == t0 + 41000);
  CHECK(gyro.poll(&s, 50000) == Status::kTimeout);  // t0 + 91 ms
  CHECK(gyro.poll(&s, 50000) == Status::kStale);    // t0 + 141 ms: 120 ms after the last
  CHECK(gyro.stats().stale_events == 1);
  const uint64_t before = clock.now_us();
  CHECK(gyro.poll(&s, 30000) == Status::kStale);
  CHECK(clock.now_us() - before == 30000);
  CHECK(gyro.stats().stale_events == 1);

  bus.push(gyro_frame(42, clock.now_us() + 500));
  REQUIRE(gyro.poll(&s, 30000) == Status::kOk);
  CHECK(s.rate_radps == 42 * kLsb);
  CHECK(gyro.decoder().healthy());
}

TEST_CASE("CanYawRateSensor: bad config, bus-off and transport failures") {
  FakeClock clock;
  ScriptedCanBus bus(clock);
  cg::Config bad = gyro_config();
  bad.rate_bits = 24;
  cg::CanYawRateSensor broken(bus, clock, bad);
  const char* why = nullptr;
  CHECK(broken.init(&why) == Status::kInvalidArgument);
  REQUIRE(why != nullptr);
  YawRateSample s;
  CHECK(broken.poll(&s, 1000) == Status::kNotReady);

  cg::CanYawRateSensor gyro(bus, clock, gyro_config());
  REQUIRE(gyro.init(nullptr) == Status::kOk);
  const poleslam::test::ErrorFrameReplies r =
      poleslam::test::play_error_frames(bus, [&] { return gyro.poll(&s, 1000); });
  CHECK(r.after_warning == Status::kTimeout);  // counted, not fatal
  CHECK(r.after_bus_off == Status::kBusOff);
  CHECK(gyro.stats().bus_errors == 2);
  bus.fail_receive = Status::kDisconnected;
  CHECK(gyro.poll(&s, 10000) == Status::kDisconnected);
  bus.fail_receive = Status::kIoError;
  CHECK(gyro.poll(&s, 10000) == Status::kIoError);
}

TEST_CASE("GyroTapBus: the wheel encoder and the gyro share one bus, each sees its own frames") {
  FakeClock clock;
  ScriptedCanBus bus(clock);
  cg::GyroDecoder gyro(gyro_config());
  cg::GyroTapBus tap(bus, gyro);

  ce::AdapterConfig a;
  a.decoder.pairing = ce::Pairing::kFreeRunning;
  a.decoder.left.node_id = 1;
  a.decoder.right.node_id = 2;
  a.decoder.right.direction = -1;
  a.decoder.expected_period_us = 20000;
  ce::CanWheelEncoder enc(tap, clock, a);
  REQUIRE(enc.init(nullptr) == Status::kOk);

  // Encoders at 50 Hz (left then right 200 us later), the gyro at 100 Hz in between.
  const uint64_t t0 = clock.now_us();
  for (uint32_t k = 0; k < 6; ++k) {
    const uint64_t t = t0 + 1000 + k * 20000;
    bus.push(tpdo_frame(1, 100 * k, t));
    bus.push(tpdo_frame(2, 0u - 100u * k, t + 200));
  }
  for (int j = 0; j < 12; ++j) {
    bus.push(gyro_frame(static_cast<int16_t>(10 * (j + 1)), t0 + 500 + j * 10000));
  }

  std::vector<WheelIncrement> incs;
  std::vector<YawRateSample> rates;
  WheelIncrement w;
  YawRateSample y;
  for (int i = 0; i < 20 && incs.size() < 5; ++i) {
    if (enc.poll(&w, 50000) == Status::kOk) incs.push_back(w);
    while (tap.pop(&y) == Status::kOk) rates.push_back(y);
  }
  // The gyro frames after the last encoder frame arrive while the encoder waits for more.
  CHECK(enc.poll(&w, 20000) == Status::kTimeout);
  while (tap.pop(&y) == Status::kOk) rates.push_back(y);
  CHECK(tap.pop(&y) == Status::kWouldBlock);
  CHECK(tap.pop(nullptr) == Status::kInvalidArgument);

  REQUIRE(incs.size() == 5);
  for (const WheelIncrement& inc : incs) {
    CHECK(inc.left_rad == doctest::Approx(100 * kTwoPi / 4096).epsilon(1e-12));
    CHECK(inc.right_rad == doctest::Approx(100 * kTwoPi / 4096).epsilon(1e-12));
  }
  REQUIRE(rates.size() == 12);
  for (size_t j = 0; j < rates.size(); ++j) {
    CHECK(rates[j].stamp_us == t0 + 500 + j * 10000);
    CHECK(rates[j].rate_radps == static_cast<double>(10 * (j + 1)) * kLsb);
  }
  CHECK(enc.stats().ignored == 12);   // the gyro's frames, to the encoder decoder
  CHECK(gyro.stats().ignored == 12);  // the encoders' frames, to the gyro decoder
  CHECK(gyro.stats().samples == 12);
  CHECK(tap.overflows() == 0);
  CHECK(tap.state() == CanBusState::kErrorActive);
  CHECK(tap.stats().rx_frames == 24);
}

TEST_CASE("GyroTapBus: a full queue drops the oldest sample and counts it") {
  FakeClock clock;
  ScriptedCanBus bus(clock);
  cg::GyroDecoder gyro(gyro_config());
  cg::GyroTapBus tap(bus, gyro);
  const uint64_t t0 = clock.now_us();
  const uint32_t n = cg::GyroTapBus::kQueueCapacity + 8;
  for (uint32_t j = 0; j < n; ++j) bus.push(gyro_frame(static_cast<int16_t>(j), t0 + 100 + j));
  CanFrame f;
  for (uint32_t j = 0; j < n; ++j) REQUIRE(tap.receive(&f, 1000) == Status::kOk);
  CHECK(tap.receive(&f, 1000) == Status::kTimeout);
  CHECK(tap.queued() == cg::GyroTapBus::kQueueCapacity);
  CHECK(tap.overflows() == 8);
  YawRateSample y;
  REQUIRE(tap.pop(&y) == Status::kOk);
  CHECK(y.stamp_us == t0 + 100 + 8);  // the 8 oldest are gone
  CHECK(y.rate_radps == 8 * kLsb);
  uint32_t left = 1;
  while (tap.pop(&y) == Status::kOk) ++left;
  CHECK(left == cg::GyroTapBus::kQueueCapacity);
  CHECK(y.stamp_us == t0 + 100 + n - 1);

  // send() passes through unchanged.
  CanFrame out;
  out.id = 0x080;
  CHECK(tap.send(out, 1000) == Status::kOk);
  REQUIRE(bus.sent.size() == 1);
  CHECK(bus.sent[0].id == 0x080);
}
