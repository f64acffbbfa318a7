// CanWheelEncoder (hal::WheelEncoder adapter) over a scripted fake bus and a simulated clock.
#include <doctest/doctest.h>

#include <cstddef>
#include <deque>
#include <vector>

#include "can_encoder/can_wheel_encoder.hpp"
#include "units/angle.hpp"

using poleslam::hal::CanBusState;
using poleslam::hal::CanBusStats;
using poleslam::hal::CanFrame;
using poleslam::hal::Status;
using poleslam::hal::WheelIncrement;
namespace ce = poleslam::drivers::can_encoder;

namespace {

using poleslam::units::kTwoPi;

class SimClock final : public poleslam::hal::Clock {
 public:
  uint64_t now_us() const override { return t_; }
  uint64_t t_ = 1000000;
};

// Frames become receivable at their stamp; waiting advances the simulated clock. When `drives`
// is on, every SYNC the encoder sends is answered by both drives (synchronous TPDOs).
class ScriptedBus final : public poleslam::hal::CanBus {
 public:
  explicit ScriptedBus(SimClock& clock) : clock_(clock) {}
  Status send(const CanFrame& f, uint32_t) override {
    if (fail_send != Status::kOk) return fail_send;
    sent.push_back(f);
    if (drives && f.raw_id() == 0x080) {
      left_counts += 50;
      right_counts -= 50;
      if (!right_silent) push(tpdo(2, right_counts, clock_.t_ + 400));
      push(tpdo(1, left_counts, clock_.t_ + 200));
    }
    return Status::kOk;
  }
  Status receive(CanFrame* out, uint32_t timeout_us) override {
    if (fail_receive != Status::kOk) return fail_receive;
    const uint64_t deadline = clock_.t_ + timeout_us;
    if (!queue.empty() && queue.front().stamp_us <= deadline) {
      if (queue.front().stamp_us > clock_.t_) clock_.t_ = queue.front().stamp_us;
      *out = queue.front();
      queue.pop_front();
      return Status::kOk;
    }
    clock_.t_ = deadline;
    return Status::kTimeout;
  }
  CanBusState state() const override { return bus_state; }
  CanBusStats stats() const override { return {}; }

  void push(const CanFrame& f) {
    auto it = queue.begin();
    while (it != queue.end() && it->stamp_us <= f.stamp_us) ++it;
    queue.insert(it, f);
  }
  static CanFrame tpdo(uint8_t node, uint32_t counts, uint64_t t) {
    CanFrame f;
    f.id = 0x180 + node;
    f.dlc = 4;
    for (int i = 0; i < 4; ++i) f.data[i] = static_cast<uint8_t>(counts >> (8 * i));
    f.stamp_us = t;
    return f;
  }

  SimClock& clock_;
  std::deque<CanFrame> queue;
  std::vector<CanFrame> sent;
  bool drives = false;
  bool right_silent = false;
  uint32_t left_counts = 0;
  uint32_t right_counts = 0;
  Status fail_send = Status::kOk;
  Status fail_receive = Status::kOk;
  CanBusState bus_state = CanBusState::kErrorActive;
};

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
  SyncProducerRig() { bus.drives = true; }

  SimClock clock;
  ScriptedBus bus{clock};
  ce::CanWheelEncoder enc{bus, clock, config()};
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
  bus.right_silent = true;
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
  bus.right_silent = false;
  ok = 0;
  for (int i = 0; i < 50 && ok < 1; ++i) ok += enc.poll(&w, 50000) == Status::kOk;
  CHECK(ok == 1);
  CHECK(w.left_rad == doctest::Approx(50 * kTwoPi / 4096));  // first after re-anchor: 1 tick
  CHECK(enc.stats().resyncs == 1);
}

TEST_CASE("adapter with SYNC from another node, and transport failures passed through") {
  SimClock clock;
  ScriptedBus bus(clock);
  ce::AdapterConfig a = adapter_config();
  ce::CanWheelEncoder enc(bus, clock, a);
  REQUIRE(enc.init(nullptr) == Status::kOk);
  for (int k = 0; k < 3; ++k) {
    CanFrame s;
    s.id = 0x080;
    s.dlc = 1;
    s.data[0] = static_cast<uint8_t>(k + 1);
    s.stamp_us = clock.t_ + 1000 + k * 20000;
    bus.push(s);
    bus.push(ScriptedBus::tpdo(1, 100 * k, s.stamp_us + 100));
    bus.push(ScriptedBus::tpdo(2, 0u - 100u * k, s.stamp_us + 200));
  }
  WheelIncrement w;
  CHECK(enc.poll(&w, 100000) == Status::kOk);
  CHECK(w.left_rad == doctest::Approx(100 * kTwoPi / 4096));
  CHECK(enc.poll(&w, 100000) == Status::kOk);
  CHECK(enc.poll(&w, 10000) == Status::kTimeout);
  CHECK(bus.sent.empty());  // not the SYNC producer
  CanFrame err;
  err.id = CanFrame::kErrorFlag | 0x004;  // controller warning: counted, not fatal
  err.dlc = 8;
  err.stamp_us = clock.t_ + 10;
  bus.push(err);
  CHECK(enc.poll(&w, 1000) == Status::kTimeout);
  err.id = CanFrame::kErrorFlag | 0x040;  // bus-off
  err.stamp_us = clock.t_ + 10;
  bus.push(err);
  bus.bus_state = CanBusState::kBusOff;  // as the transport reports after that frame
  CHECK(enc.poll(&w, 1000) == Status::kBusOff);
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
  clock.t_ += 20000;
  CHECK(enc.poll(&w, 30000) == Status::kBusOff);
}
