// modbus_server/handoff.hpp: lock-free hand-offs between the estimator thread and the server
// thread. Header-only, no allocation, no system calls.
//
// SeqLock<T>: one writer, any number of readers. write() is wait-free (a fixed number of atomic
// stores); read() retries while a write is in progress. The payload is kept in atomic words so
// the concurrent copy is not a data race (no UB, clean under TSan).
// SpscQueue<T, N>: one producer thread, one consumer thread, fixed capacity N (a power of two);
// push() and pop() are wait-free and fail instead of blocking.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>

namespace poleslam::platform::modbus {

template <typename T>
class SeqLock {
  static_assert(std::is_trivially_copyable<T>::value, "SeqLock payload must be trivially copyable");

 public:
  SeqLock() {
    for (auto& w : words_) w.store(0, std::memory_order_relaxed);
  }

  /// Single writer only. Wait-free.
  void write(const T& value) {
    uint64_t buf[kWords] = {};
    std::memcpy(buf, &value, sizeof(T));
    const uint64_t s = seq_.load(std::memory_order_relaxed);
    seq_.store(s + 1, std::memory_order_relaxed);  // odd: write in progress
    // Release stores: no word can become visible before the odd sequence number above.
    // (Per-word ordering instead of a fence: same code on x86, and ThreadSanitizer models it.)
    for (size_t i = 0; i < kWords; ++i) words_[i].store(buf[i], std::memory_order_release);
    seq_.store(s + 2, std::memory_order_release);
  }

  /// Copies a consistent value into *out. Gives up after `max_tries` torn reads (only possible
  /// while the writer publishes back to back) and returns false with *out untouched.
  bool read(T* out, int max_tries = 1000) const {
    for (int attempt = 0; attempt < max_tries; ++attempt) {
      const uint64_t s1 = seq_.load(std::memory_order_acquire);
      if (s1 & 1u) continue;
      uint64_t buf[kWords];
      // Acquire loads: the second sequence read cannot move before any word read.
      for (size_t i = 0; i < kWords; ++i) buf[i] = words_[i].load(std::memory_order_acquire);
      const uint64_t s2 = seq_.load(std::memory_order_relaxed);
      if (s1 == s2) {
        std::memcpy(out, buf, sizeof(T));
        return true;
      }
    }
    return false;
  }

  /// Number of completed writes.
  uint64_t writes() const { return seq_.load(std::memory_order_acquire) / 2; }

 private:
  static constexpr size_t kWords = (sizeof(T) + 7) / 8;
  std::atomic<uint64_t> seq_{0};
  std::atomic<uint64_t> words_[kWords];
};

template <typename T, size_t N>
class SpscQueue {
  static_assert(N >= 2 && (N & (N - 1)) == 0, "capacity must be a power of two");
  static_assert(std::is_trivially_copyable<T>::value, "queue items must be trivially copyable");

 public:
  /// Producer thread only. @return false when full.
  bool push(const T& item) {
    const size_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_.load(std::memory_order_acquire) >= N) return false;
    items_[head & (N - 1)] = item;
    head_.store(head + 1, std::memory_order_release);
    return true;
  }
  /// Consumer thread only. @return false when empty.
  bool pop(T* out) {
    const size_t tail = tail_.load(std::memory_order_relaxed);
    if (tail == head_.load(std::memory_order_acquire)) return false;
    *out = items_[tail & (N - 1)];
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }
  /// Producer thread: true when push() would fail.
  bool full() const {
    return head_.load(std::memory_order_relaxed) - tail_.load(std::memory_order_acquire) >= N;
  }

 private:
  T items_[N] = {};
  alignas(64) std::atomic<size_t> head_{0};
  alignas(64) std::atomic<size_t> tail_{0};
};

}  // namespace poleslam::platform::modbus
