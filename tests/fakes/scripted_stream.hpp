// ScriptedStream: a hal::ByteStream whose received bytes are queued by the test (or by on_write,
// playing the device), with scripted disconnects and failed reconnects, in FakeClock time.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <vector>

#include "fakes/fake_clock.hpp"
#include "hal/byte_stream.hpp"

namespace poleslam::test {

/// Bytes come out of read() in chunks of at most max_chunk (each read costs read_cost_us of
/// simulated time); an empty queue makes read() let the whole timeout pass and return 0.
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

}  // namespace poleslam::test
