// can_log/replay_can_bus.hpp: a hal::CanBus that plays back recorded frames (a parsed candump
// log) and a hal::Clock that follows the log's time, so a recorded run goes through the very
// same driver code as the live bus.
//
// receive() returns the next record immediately (no real-time pacing: replays are as fast as
// the consumer) and advances clock() to its stamp. At the end of the log receive() returns
// kDisconnected. send() appends to sent() (the log of what the driver transmitted) unless the
// capacity given at construction is reached (then kOverflow). Single-threaded use only.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "can_log/candump.hpp"
#include "hal/can_bus.hpp"
#include "hal/clock.hpp"

namespace poleslam::drivers::can_log {

class ReplayClock final : public hal::Clock {
 public:
  uint64_t now_us() const override { return now_us_; }
  void advance_to(uint64_t t_us) {
    if (t_us > now_us_) now_us_ = t_us;
  }

 private:
  uint64_t now_us_ = 0;
};

class ReplayCanBus final : public hal::CanBus {
 public:
  /// Takes the records (moved in). Frames whose iface differs from `iface` are skipped unless
  /// iface is empty. max_sent bounds the sent() log (preallocated).
  explicit ReplayCanBus(std::vector<CandumpRecord> records, std::string_view iface = {},
                        size_t max_sent = 4096);

  hal::Status send(const hal::CanFrame& frame, uint32_t timeout_us) override;
  hal::Status receive(hal::CanFrame* out, uint32_t timeout_us) override;
  hal::CanBusState state() const override { return state_; }
  hal::CanBusStats stats() const override { return stats_; }

  const hal::Clock& clock() const { return clock_; }
  const std::vector<hal::CanFrame>& sent() const { return sent_; }
  size_t remaining() const { return records_.size() - next_; }
  void rewind();

 private:
  std::vector<CandumpRecord> records_;
  char iface_[CandumpRecord::kMaxIfaceLen + 1] = {};
  size_t next_ = 0;
  size_t max_sent_;
  std::vector<hal::CanFrame> sent_;
  ReplayClock clock_;
  hal::CanBusState state_ = hal::CanBusState::kErrorActive;
  hal::CanBusStats stats_;
};

}  // namespace poleslam::drivers::can_log
