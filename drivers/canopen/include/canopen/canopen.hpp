// canopen/canopen.hpp: the CiA 301 pieces every CANopen device decoder here needs (wheel drives,
// drivers/can_encoder; the gyro, drivers/can_gyro): predefined identifiers, NMT states as a
// heartbeat carries them, the heartbeat frame's check, and little-endian data fields.
// Header-only, no state, no allocation.
#pragma once

#include <cstdint>

#include "hal/can_bus.hpp"
#include "hal/status.hpp"

namespace poleslam::drivers::canopen {

constexpr uint32_t kCobSync = 0x080;
constexpr uint32_t kCobTpdo1 = 0x180;      ///< + node id
constexpr uint32_t kCobHeartbeat = 0x700;  ///< + node id

/// CiA 301 NMT states as carried in the heartbeat byte.
enum class NmtState : uint8_t {
  kBootUp = 0x00,
  kStopped = 0x04,
  kOperational = 0x05,
  kPreOperational = 0x7F,
  kUnknown = 0xFF,  ///< no heartbeat seen yet (not on the wire)
};

/// A heartbeat frame's state. @return kOk with *state, or kMalformed for a DLC other than 1 or
/// a state byte CiA 301 does not define (bit 7, the node-guarding toggle, is ignored).
inline hal::Status parse_heartbeat(const hal::CanFrame& f, NmtState* state) {
  const uint8_t s = static_cast<uint8_t>(f.data[0] & 0x7Fu);
  if (f.dlc != 1 || !(s == 0x00 || s == 0x04 || s == 0x05 || s == 0x7F)) {
    return hal::Status::kMalformed;
  }
  *state = static_cast<NmtState>(s);
  return hal::Status::kOk;
}

/// The unsigned little-endian field of `bytes` (1..4) bytes at data[offset] (CANopen byte order).
inline uint32_t read_le(const uint8_t* data, int offset, int bytes) {
  uint32_t v = 0;
  for (int i = 0; i < bytes; ++i) v |= static_cast<uint32_t>(data[offset + i]) << (8 * i);
  return v;
}

/// A decoder's time base, from the frame stamps it is given: the first one (silence before
/// anything was heard is measured from it) and the latest (a stamp that goes back does not move
/// it, so supervision deadlines never run backwards).
struct FrameClock {
  bool started = false;
  uint64_t start_us = 0;
  uint64_t now_us = 0;
  /// @return the latest stamp, `t_us` included.
  uint64_t advance(uint64_t t_us) {
    if (!started) {
      started = true;
      start_us = t_us;
    }
    if (t_us > now_us) now_us = t_us;
    return now_us;
  }
};

/// Do the byte spans [a, a + n) and [b, b + m) overlap? (A config check: a counter byte inside
/// a data field.)
constexpr bool overlaps(int a, int n, int b, int m) {
  return a < b + m && b < a + n;
}

}  // namespace poleslam::drivers::canopen
