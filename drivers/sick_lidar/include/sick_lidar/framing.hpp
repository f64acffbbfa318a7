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
};

}  // namespace poleslam::drivers::sick
