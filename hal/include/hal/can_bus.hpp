// hal/can_bus.hpp: a classic CAN 2.0 bus (SocketCAN on the robot, UDP/Unix sockets for HIL).
#pragma once

#include <cstdint>

#include "hal/status.hpp"

namespace poleslam::hal {

/// One classic CAN frame as it crossed the bus.
struct CanFrame {
  static constexpr uint32_t kExtendedFlag = 0x80000000u;  ///< id is 29-bit
  static constexpr uint32_t kRtrFlag = 0x40000000u;       ///< remote transmission request
  static constexpr uint32_t kErrorFlag = 0x20000000u;     ///< error frame (id holds error class)
  static constexpr uint32_t kIdMask = 0x1FFFFFFFu;

  uint32_t id = 0;          ///< identifier plus the flags above
  uint8_t dlc = 0;          ///< data length 0..8
  uint8_t data[8] = {};
  uint64_t stamp_us = 0;    ///< host monotonic receive time (kernel stamp where available)

  uint32_t raw_id() const { return id & kIdMask; }
  bool is_error() const { return (id & kErrorFlag) != 0; }
};

enum class CanBusState : uint8_t { kStopped, kErrorActive, kErrorWarning, kErrorPassive, kBusOff };

struct CanBusStats {
  uint64_t rx_frames = 0;
  uint64_t tx_frames = 0;
  uint64_t rx_errors = 0;      ///< error frames / failed reads
  uint64_t tx_errors = 0;
  uint64_t rx_overruns = 0;    ///< frames the kernel or transport dropped
  uint64_t bus_off_events = 0;
};

/// CAN bus. Receive and send may be called from different threads.
class CanBus {
 public:
  virtual ~CanBus() = default;
  /// Sends one frame, waiting at most `timeout_us` for room. @return kOk, kTimeout, kBusOff, kIoError.
  virtual Status send(const CanFrame& frame, uint32_t timeout_us) = 0;
  /// Receives one frame (stamped) within `timeout_us`. @return kOk, kTimeout, kDisconnected, kIoError.
  /// Error frames are delivered too (is_error()), so the caller sees bus trouble in order.
  virtual Status receive(CanFrame* out, uint32_t timeout_us) = 0;
  virtual CanBusState state() const = 0;
  virtual CanBusStats stats() const = 0;
};

}  // namespace poleslam::hal
