// Test doubles for the SICK adapters (simulated clock, scripted byte stream) and a framer feed
// loop shared by the framer tests.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <vector>

#include "hal/byte_stream.hpp"
#include "hal/clock.hpp"
#include "sick_lidar/framing.hpp"

namespace poleslam::test {

class FakeClock final : public hal::Clock {
 public:
  uint64_t now_us() const override { return t_; }
  void advance(uint64_t d) { t_ += d; }

 private:
  uint64_t t_ = 1000000;
};

/// Bytes queued by the test (or by on_write, playing the device) come out of read() in chunks
/// of at most max_chunk; an empty queue makes read() let the simulated time pass.
class ScriptedStream final : public hal::ByteStream {
 public:
  explicit ScriptedStream(FakeClock& c) : clock_(c) {}
  int32_t read(uint8_t* dst, size_t max_len, uint32_t timeout_us) override {
    if (disconnected) return hal::read_error_code(hal::Status::kDisconnected);
    if (rx.empty()) {
      clock_.advance(timeout_us > 0 ? timeout_us : 1);
      return 0;
    }
    size_t n = rx.size() < max_len ? rx.size() : max_len;
    if (n > max_chunk) n = max_chunk;
    for (size_t i = 0; i < n; ++i) {
      dst[i] = rx.front();
      rx.pop_front();
    }
    clock_.advance(read_cost_us);
    return static_cast<int32_t>(n);
  }
  hal::Status write(const uint8_t* src, size_t len, uint32_t) override {
    if (disconnected) return hal::Status::kDisconnected;
    writes.emplace_back(src, src + len);
    if (on_write) on_write(src, len);
    return hal::Status::kOk;
  }
  hal::Status set_baud_rate(uint32_t baud) override {
    bauds.push_back(baud);
    baud_rx_pending.push_back(rx.size());
    return hal::Status::kOk;
  }
  hal::Status reconnect() override {
    ++reconnects;
    if (fail_reconnects > 0) {
      --fail_reconnects;
      return hal::Status::kDisconnected;
    }
    disconnected = false;
    rx.clear();
    if (on_reconnect) on_reconnect();
    return hal::Status::kOk;
  }
  void push(const uint8_t* p, size_t n) { rx.insert(rx.end(), p, p + n); }
  void push(const std::vector<uint8_t>& v) { push(v.data(), v.size()); }

  std::deque<uint8_t> rx;
  std::vector<std::vector<uint8_t>> writes;
  std::vector<uint32_t> bauds;
  std::vector<size_t> baud_rx_pending;  ///< bytes still unread when set_baud_rate was called
  std::function<void(const uint8_t*, size_t)> on_write;
  std::function<void()> on_reconnect;
  size_t max_chunk = 4096;
  uint64_t read_cost_us = 100;
  bool disconnected = false;
  int reconnects = 0;
  int fail_reconnects = 0;

 private:
  FakeClock& clock_;
};

/// Feeds `bytes` to a framer in pieces cut at `cuts` (sorted offsets) and counts events.
struct FrameCounts {
  int telegrams = 0, rejected = 0, acks = 0, naks = 0;
};

/// Feeds `bytes` to `framer` in pieces cut at `cuts` (sorted offsets), calling `on_event(ev)`
/// for every event but kNeedMore. @return bytes left unconsumed (a framer must take them all).
template <class Framer, class OnEvent>
size_t feed_pieces(Framer& framer, const std::vector<uint8_t>& bytes, std::vector<size_t> cuts,
                   OnEvent on_event) {
  size_t left = 0;
  cuts.push_back(bytes.size());
  size_t from = 0;
  for (size_t cut : cuts) {
    const uint8_t* p = bytes.data() + from;
    size_t len = cut - from;
    for (;;) {
      const drivers::sick::FrameEvent ev = framer.feed(&p, &len);
      if (ev == drivers::sick::FrameEvent::kNeedMore) break;
      on_event(ev);
    }
    left += len;
    from = cut;
  }
  return left;
}

}  // namespace poleslam::test
