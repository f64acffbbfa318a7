// CanWheelEncoder (hal::WheelEncoder adapter) over the scripted fake bus and clock (tests/fakes).
#include <doctest/doctest.h>

#include <cstddef>
#include <vector>

#include "can_encoder/can_wheel_encoder.hpp"
#include "fakes/fake_clock.hpp"
#include "fakes/scripted_can_bus.hpp"
#include "units/angle.hpp"

using poleslam::hal::CanBusState;
using poleslam::hal::CanFrame;
using poleslam::hal::Status;
using poleslam::hal::WheelIncrement;
namespace ce = poleslam::drivers::can_encoder;
using poleslam::units::kTwoPi;

namespace {

using poleslam::test::FakeClock;
using poleslam::test::ScriptedCanBus;
using poleslam::test::tpdo_frame;

ce::AdapterConfig adapter_config() {
  ce::AdapterConfig a;
  a.decoder.left.node_id = 1;
  a.decoder.right.node_id = 2;
  a.decoder.right.direction = -1;
  a.decoder.left.counts_per_rev = 4096;
  a.decoder.right.counts_per_rev = 4096;
  a.decoder.stale_timeout_us = 100000;
  return a;
}

// The adapter as SYNC producer (every 20 ms) on a bus whose drives answer each SYNC; not yet
// initialised, so a test can look at it before init().
struct SyncProducerRig {
  static ce::AdapterConfig config() {
    ce::AdapterConfig a = adapter_config();
    a.produce_sync_period_us = 20000;
    return a;
  }
  // Both drives latch on every SYNC the adapter sends and answer with their TPDOs (+50 counts
  // each, the right one mounted mirrored); right_silent mutes the right drive.
  SyncProducerRig() {
    bus.on_send = [this](const CanFrame& f) {
      if (f.raw_id() != 0x080) return;
      left_counts += 50;
      right_counts -= 50;
      if (!right_silent) bus.push(tpdo_frame(2, right_counts, clock.now_us() + 400));
      bus.push(tpdo_frame(1, left_counts, clock.now_us() + 200));
    };
  }

  FakeClock clock;
  ScriptedCanBus bus{clock};
  ce::CanWheelEncoder enc{bus, clock, config()};
  bool right_silent = false;
  uint32_t left_counts = 0;
  uint32_t right_counts = 0;
};

}  // namespace

TEST_CASE_FIXTURE(SyncProducerRig,
                  "adapter as SYNC producer: increments at the SYNC grid with the exact rotation") {
  WheelIncrement w;
  CHECK(enc.poll(&w, 1000) == Status::kNotReady);
  REQUIRE(enc.init(nullptr) == Status::kOk);
  std::vector<WheelIncrement> incs;
  for (int i = 0; i < 200 && incs.size() < 10; ++i) {
    const Status s = enc.poll(&w, 50000);
    REQUIRE((s == Status::kOk || s == Status::kTimeout));
    if (s == Status::kOk) incs.push_back(w);
  }
  REQUIRE(incs.size() == 10);
  for (size_t i = 0; i < incs.size(); ++i) {
    CHECK(incs[i].left_rad == doctest::Approx(50 * kTwoPi / 4096));
    CHECK(incs[i].right_rad == doctest::Approx(50 * kTwoPi / 4096));
    CHECK(incs[i].dt_s == doctest::Approx(0.02));
    if (i > 0) CHECK(incs[i].stamp_us - incs[i - 1].stamp_us == 20000);
  }
  CHECK(enc.sync_sent() >= 11);
  // SYNC counter runs 1, 2, 3 ... in the sent frames
  REQUIRE(bus.sent.size() >= 3);
  CHECK(bus.sent[0].dlc == 1);
  CHECK(bus.sent[0].data[0] == 1);
  CHECK(bus.sent[2].data[0] == 3);
  CHECK(enc.stats().increments == 10);
}

TEST_CASE_FIXTURE(SyncProducerRig,
                  "adapter reports kStale promptly when a drive goes silent, kTimeout otherwise") {
  REQUIRE(enc.init(nullptr) == Status::kOk);
  WheelIncrement w;
  int ok = 0;
  for (int i = 0; i < 50 && ok < 3; ++i) ok += enc.poll(&w, 50000) == Status::kOk;
  REQUIRE(ok == 3);
  const uint64_t incs_before = enc.stats().increments;
  right_silent = true;
  Status s = Status::kOk;
  int polls = 0;
  while (s != Status::kStale && polls < 50) {
    s = enc.poll(&w, 30000);
    ++polls;
  }
  CHECK(s == Status::kStale);
  CHECK(enc.stats().increments == incs_before);
  CHECK(enc.stats().wheel[1].stale_events == 1);
  // While stale, poll waits its timeout and says kStale (no busy loop, no increments).
  const uint64_t t0 = clock.now_us();
  CHECK(enc.poll(&w, 30000) == Status::kStale);
  CHECK(clock.now_us() - t0 >= 30000);
  right_silent = false;
  ok = 0;
  for (int i = 0; i < 50 && ok < 1; ++i) ok += enc.poll(&w, 50000) == Status::kOk;
  CHECK(ok == 1);
  CHECK(w.left_rad == doctest::Approx(50 * kTwoPi / 4096));  // first after re-anchor: 1 tick
  CHECK(enc.stats().resyncs == 1);
}

TEST_CASE("adapter with SYNC from another node, and transport failures passed through") {
  FakeClock clock;
  ScriptedCanBus bus(clock);
  ce::AdapterConfig a = adapter_config();
  ce::CanWheelEncoder enc(bus, clock, a);
  REQUIRE(enc.init(nullptr) == Status::kOk);
  for (int k = 0; k < 3; ++k) {
    CanFrame s;
    s.id = 0x080;
    s.dlc = 1;
    s.data[0] = static_cast<uint8_t>(k + 1);
    s.stamp_us = clock.now_us() + 1000 + k * 20000;
    bus.push(s);
    bus.push(tpdo_frame(1, 100 * k, s.stamp_us + 100));
    bus.push(tpdo_frame(2, 0u - 100u * k, s.stamp_us + 200));
  }
  WheelIncrement w;
  CHECK(enc.poll(&w, 100000) == Status::kOk);
  CHECK(w.left_rad == doctest::Approx(100 * kTwoPi / 4096));
  CHECK(enc.poll(&w, 100000) == Status::kOk);
  CHECK(enc.poll(&w, 10000) == Status::kTimeout);
  CHECK(bus.sent.empty());  // not the SYNC producer
  const poleslam::test::ErrorFrameReplies r =
      poleslam::test::play_error_frames(bus, [&] { return enc.poll(&w, 1000); });
  CHECK(r.after_warning == Status::kTimeout);  // counted, not fatal
  CHECK(r.after_bus_off == Status::kBusOff);
  CHECK(enc.stats().bus_errors == 2);
  bus.fail_receive = Status::kBusOff;
  CHECK(enc.poll(&w, 10000) == Status::kBusOff);
  bus.fail_receive = Status::kDisconnected;
  CHECK(enc.poll(&w, 10000) == Status::kDisconnected);

  ce::AdapterConfig bad = adapter_config();
  bad.produce_sync_period_us = 20000;
  bad.decoder.pairing = ce::Pairing::kFreeRunning;
  ce::CanWheelEncoder enc2(bus, clock, bad);
  const char* why = nullptr;
  CHECK(enc2.init(&why) == Status::kInvalidArgument);
  CHECK(why != nullptr);
}

TEST_CASE_FIXTURE(SyncProducerRig,
                  "SYNC producer: a failed SYNC send opens no epoch; bus-off is reported") {
  REQUIRE(enc.init(nullptr) == Status::kOk);
  bus.fail_send = Status::kTimeout;
  WheelIncrement w;
  CHECK(enc.poll(&w, 30000) == Status::kTimeout);
  CHECK(enc.sync_send_failures() >= 1);
  CHECK(enc.stats().sync_frames == 0);
  bus.fail_send = Status::kBusOff;
  clock.advance(20000);
  CHECK(enc.poll(&w, 30000) == Status::kBusOff);
}
