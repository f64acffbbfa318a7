// Fakes of the two device classes the runtime reads (hal::RangeScanner, hal::WheelEncoder), in
// FakeClock time: the test scripts what poll() returns and when, device faults included.
//
// Each scripted event is due at a clock time. poll(out, timeout) returns the first event due by
// now + timeout, advancing the clock to its time (never backwards); when none is due it lets the
// whole timeout pass and returns kTimeout. An event carries a status: kOk delivers its value,
// anything else (kStale, kDisconnected, ...) is returned as the device would report it.
#pragma once

#include <cstdint>
#include <deque>
#include <memory>

#include "fakes/fake_clock.hpp"
#include "hal/range_scanner.hpp"
#include "hal/wheel_encoder.hpp"

namespace poleslam::test {

/// Events of type T in due-time order, served in FakeClock time (shared by both fakes).
template <typename T>
class ScriptedEvents {
 public:
  struct Event {
    uint64_t due_us = 0;
    hal::Status status = hal::Status::kOk;
    std::shared_ptr<const T> value;  ///< shared: a ScanFrame is ~14 KB, copies stay cheap
  };
  explicit ScriptedEvents(FakeClock& clock) : clock_(clock) {}

  /// Queues `value` (or a failure status) due at `due_us`, after events due at the same time.
  void add(uint64_t due_us, const T& value, hal::Status status = hal::Status::kOk) {
    Event e{due_us, status, std::make_shared<const T>(value)};
    auto it = events_.begin();
    while (it != events_.end() && it->due_us <= due_us) ++it;
    events_.insert(it, std::move(e));
  }
  void add_status(uint64_t due_us, hal::Status status) { add(due_us, T{}, status); }

  hal::Status poll(T* out, uint32_t timeout_us) {
    ++polls_;
    const uint64_t deadline = clock_.now_us() + timeout_us;
    if (events_.empty() || events_.front().due_us > deadline) {
      clock_.advance_to(deadline);
      return hal::Status::kTimeout;
    }
    const Event e = events_.front();
    events_.pop_front();
    clock_.advance_to(e.due_us);
    if (e.status == hal::Status::kOk) *out = *e.value;
    return e.status;
  }
  size_t pending() const { return events_.size(); }
  uint64_t polls() const { return polls_; }

 private:
  FakeClock& clock_;
  std::deque<Event> events_;
  uint64_t polls_ = 0;
};

class FakeRangeScanner final : public hal::RangeScanner {
 public:
  explicit FakeRangeScanner(FakeClock& clock) : events(clock) {}
  hal::Status poll(hal::ScanFrame* out, uint32_t timeout_us) override {
    const hal::Status s = events.poll(out, timeout_us);
    if (s == hal::Status::kOk) ++stats_.scans_ok;
    if (s == hal::Status::kStale) ++stats_.watchdog_trips;
    if (s == hal::Status::kDisconnected) ++stats_.reconnects;
    return s;
  }
  hal::ScannerStats stats() const override { return stats_; }
  ScriptedEvents<hal::ScanFrame> events;

 private:
  hal::ScannerStats stats_;
};

class FakeWheelEncoder final : public hal::WheelEncoder {
 public:
  explicit FakeWheelEncoder(FakeClock& clock) : events(clock) {}
  hal::Status poll(hal::WheelIncrement* out, uint32_t timeout_us) override {
    return events.poll(out, timeout_us);
  }
  ScriptedEvents<hal::WheelIncrement> events;
};

}  // namespace poleslam::test
