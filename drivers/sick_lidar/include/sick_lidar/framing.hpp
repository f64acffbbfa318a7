// sick_lidar/framing.hpp: vocabulary shared by the SICK framers.
#pragma once

#include <cstddef>
#include <cstdint>

namespace poleslam::drivers::sick {

/// What a framer produced from the bytes fed so far.
enum class FrameEvent : uint8_t {
  kNeedMore,  ///< every input byte consumed, no complete telegram yet
  kTelegram,  ///< a complete, checksum-valid telegram is available via telegram()
  kRejected,  ///< a complete telegram failed its checksum (its first byte was discarded)
  kAck,       ///< LMS2xx only: a lone ACK byte (0x06) outside a telegram
  kNak,       ///< LMS2xx only: a lone NAK byte (0x15) outside a telegram
};

/// Borrowed view of a telegram inside a framer's buffer; valid until the next feed().
struct TelegramView {
  const uint8_t* data = nullptr;
  size_t size = 0;
};

/// Counters every framer keeps. Monotonic; never reset by the framer itself.
struct FramerStats {
  uint64_t telegrams = 0;        ///< good telegrams delivered
  uint64_t rejected = 0;         ///< checksum failures
  uint64_t bytes_discarded = 0;  ///< bytes skipped while hunting for a telegram start
  uint64_t oversize = 0;         ///< starts whose length field exceeded the buffer
  uint64_t false_lengths = 0;    ///< CoLa B: starts rejected (in `rejected`) before their
                                 ///< claimed length came in: another header lay inside
};

namespace detail {

/// Buffer bookkeeping of the framers that scan a fixed buffer in place (LMS2xx, CoLa B):
/// buffered input not yet scanned is [start_, end_); the telegram delivered last stays at
/// [out_start_, out_start_ + out_size_) until the next feed() drops its pending_ bytes. The
/// buffer itself stays in the framer, sized by its protocol; the framer makes reset() and
/// stats() public.
class InPlaceFramer {
 protected:
  /// The whole feed(): alternates `scan` (returns an event, kNeedMore when it needs more bytes)
  /// with appending input until an event or until the input is used up.
  template <class Scan>
  FrameEvent feed_in_place(uint8_t* buf, size_t cap, const uint8_t** data, size_t* len, Scan scan) {
    release();
    for (;;) {
      const FrameEvent ev = scan();
      if (ev != FrameEvent::kNeedMore) return ev;
      if (*len == 0) return FrameEvent::kNeedMore;
      append(buf, cap, data, len);
    }
  }
  /// The telegram at start_ failed its checksum. Only its first byte goes: a real telegram may
  /// start inside the rejected bytes.
  FrameEvent reject_first_byte() {
    ++stats_.rejected;
    ++stats_.bytes_discarded;
    ++start_;
    return FrameEvent::kRejected;
  }
  /// Delivers [out_start, out_start + out_size) of the `total`-byte telegram at start_.
  FrameEvent deliver(size_t out_start, size_t out_size, size_t total) {
    out_start_ = out_start;
    out_size_ = out_size;
    pending_ = total;
    ++stats_.telegrams;
    return FrameEvent::kTelegram;
  }
  /// Every buffered byte was scanned and discarded: the buffer is empty again.
  FrameEvent drained() {
    start_ = end_ = 0;
    return FrameEvent::kNeedMore;
  }
  /// Drops buffered bytes; the counters stay (monotonic).
  void reset() {
    start_ = end_ = 0;
    out_start_ = out_size_ = pending_ = 0;
  }
  const FramerStats& stats() const { return stats_; }

  size_t start_ = 0, end_ = 0;
  size_t out_start_ = 0, out_size_ = 0, pending_ = 0;
  FramerStats stats_;

 private:
  /// Drops the telegram the previous feed() delivered.
  void release();
  /// Moves the unscanned bytes to the front of `buf` and appends as much input as fits.
  void append(uint8_t* buf, size_t cap, const uint8_t** data, size_t* len);
};

}  // namespace detail

}  // namespace poleslam::drivers::sick
