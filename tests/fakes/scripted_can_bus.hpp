// ScriptedCanBus: a hal::CanBus in FakeClock time. Queued frames become receivable at their
// stamp (receive() advances the clock to it, or to the deadline when none is due); on_send plays
// the devices (e.g. drives answering a SYNC with their TPDOs); failures and the bus state are
// scripted by setting the public members.
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <vector>

#include "fakes/fake_clock.hpp"
#include "hal/can_bus.hpp"

namespace poleslam::test {

class ScriptedCanBus final : public hal::CanBus {
 public:
  explicit ScriptedCanBus(FakeClock& clock) : clock_(clock) {}

  hal::Status send(const hal::CanFrame& f, uint32_t) override {
    if (fail_send != hal::Status::kOk) {
      ++stats_.tx_errors;
      return fail_send;
    }
    sent.push_back(f);
    ++stats_.tx_frames;
    if (on_send) on_send(f);
    return hal::Status::kOk;
  }
  hal::Status receive(hal::CanFrame* out, uint32_t timeout_us) override {
    if (fail_receive != hal::Status::kOk) return fail_receive;
    const uint64_t deadline = clock_.now_us() + timeout_us;
    if (!queue.empty() && queue.front().stamp_us <= deadline) {
      clock_.advance_to(queue.front().stamp_us);
      *out = queue.front();
      queue.pop_front();
      ++stats_.rx_frames;
      return hal::Status::kOk;
    }
    clock_.advance_to(deadline);
    return hal::Status::kTimeout;
  }
  hal::CanBusState state() const override { return bus_state; }
  hal::CanBusStats stats() const override { return stats_; }

  /// Queues a frame in stamp order (after frames with the same stamp).
  void push(const hal::CanFrame& f) {
    auto it = queue.begin();
    while (it != queue.end() && it->stamp_us <= f.stamp_us) ++it;
    queue.insert(it, f);
  }
  FakeClock& clock() { return clock_; }

  std::deque<hal::CanFrame> queue;
  std::vector<hal::CanFrame> sent;
  std::function<void(const hal::CanFrame&)> on_send;
  hal::Status fail_send = hal::Status::kOk;
  hal::Status fail_receive = hal::Status::kOk;
  hal::CanBusState bus_state = hal::CanBusState::kErrorActive;

 private:
  FakeClock& clock_;
  hal::CanBusStats stats_;
};

/// What a device adapter answered to the two error frames of play_error_frames().
struct ErrorFrameReplies {
  hal::Status after_warning = hal::Status::kOk;
  hal::Status after_bus_off = hal::Status::kOk;
};

/// Plays a controller-warning error frame, then a bus-off one (the bus then reports
/// kBusOff, as a transport does after it), calling poll() after each. A warning must be counted
/// and survived, bus-off reported (adapters' bus-error contract).
template <typename Poll>
ErrorFrameReplies play_error_frames(ScriptedCanBus& bus, Poll poll) {
  ErrorFrameReplies r;
  hal::CanFrame err;
  err.id = hal::CanFrame::kErrorFlag | 0x004;
  err.dlc = 8;
  err.stamp_us = bus.clock().now_us() + 10;
  bus.push(err);
  r.after_warning = poll();
  err.id = hal::CanFrame::kErrorFlag | 0x040;
  err.stamp_us = bus.clock().now_us() + 10;
  bus.push(err);
  bus.bus_state = hal::CanBusState::kBusOff;
  r.after_bus_off = poll();
  return r;
}

/// A CANopen TPDO1 of `node` carrying 32-bit little-endian position counts at byte 0.
inline hal::CanFrame tpdo_frame(uint8_t node, uint32_t counts, uint64_t stamp_us) {
  hal::CanFrame f;
  f.id = 0x180u + node;
  f.dlc = 4;
  for (int i = 0; i < 4; ++i) f.data[i] = static_cast<uint8_t>(counts >> (8 * i));
  f.stamp_us = stamp_us;
  return f;
}

/// A CANopen SYNC with its counter byte.
inline hal::CanFrame sync_frame(uint8_t counter, uint64_t stamp_us) {
  hal::CanFrame f;
  f.id = 0x080;
  f.dlc = 1;
  f.data[0] = counter;
  f.stamp_us = stamp_us;
  return f;
}

}  // namespace poleslam::test
