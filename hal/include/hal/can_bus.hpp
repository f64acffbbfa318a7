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

  uint32_t id = 0;  ///< identifier plus the flags above
  uint8_t dlc = 0;  ///< data length 0..8
  uint8_t data[8] = {};
  uint64_t stamp_us = 0;  ///< host monotonic receive time (kernel stamp where available)

  uint32_t raw_id() const { return id & kIdMask; }
  bool is_error() const { return (id & kErrorFlag) != 0; }
};

enum class CanBusState : uint8_t { kStopped, kErrorActive, kErrorWarning, kErrorPassive, kBusOff };

constexpr const char* to_string(CanBusState s) {
  switch (s) {
    case CanBusState::kStopped:
      return "stopped";
    case CanBusState::kErrorActive:
      return "error_active";
    case CanBusState::kErrorWarning:
      return "error_warning";
    case CanBusState::kErrorPassive:
      return "error_passive";
    case CanBusState::kBusOff:
      return "bus_off";
  }
  return "unknown";
}

/// Error-frame classes (SocketCAN, linux/can/error.h), held in CanFrame::id when is_error().
/// Repeated here so drivers and log replay can interpret error frames without OS headers.
namespace can_err {
constexpr uint32_t kTxTimeout = 0x001;
constexpr uint32_t kLostArbitration = 0x002;
constexpr uint32_t kController = 0x004;  ///< details in data[1] (kCrtl* below)
constexpr uint32_t kProtocol = 0x008;
constexpr uint32_t kTransceiver = 0x010;
constexpr uint32_t kNoAck = 0x020;
constexpr uint32_t kBusOff = 0x040;
constexpr uint32_t kBusError = 0x080;
constexpr uint32_t kRestarted = 0x100;
constexpr uint8_t kCrtlRxOverflow = 0x01;
constexpr uint8_t kCrtlTxOverflow = 0x02;
constexpr uint8_t kCrtlRxWarning = 0x04;
constexpr uint8_t kCrtlTxWarning = 0x08;
constexpr uint8_t kCrtlRxPassive = 0x10;
constexpr uint8_t kCrtlTxPassive = 0x20;
constexpr uint8_t kCrtlActive = 0x40;
}  // namespace can_err

struct CanBusStats {
  uint64_t rx_frames = 0;
  uint64_t tx_frames = 0;
  uint64_t rx_errors = 0;  ///< error frames / failed reads
  uint64_t tx_errors = 0;
  uint64_t rx_overruns = 0;  ///< frames the kernel or transport dropped
  uint64_t bus_off_events = 0;
};

/// Applies one error frame to a bus state and its counters (pure; shared by every transport
/// and by log replay so all of them report bus trouble the same way).
inline void apply_error_frame(const CanFrame& f, CanBusState* state, CanBusStats* stats) {
  if (!f.is_error()) return;
  ++stats->rx_errors;
  const uint32_t cls = f.id & CanFrame::kIdMask;
  if ((cls & can_err::kController) != 0 && f.dlc >= 2) {
    const uint8_t c = f.data[1];
    if ((c & (can_err::kCrtlRxOverflow | can_err::kCrtlTxOverflow)) != 0) ++stats->rx_overruns;
    if ((c & (can_err::kCrtlRxPassive | can_err::kCrtlTxPassive)) != 0) {
      *state = CanBusState::kErrorPassive;
    } else if ((c & (can_err::kCrtlRxWarning | can_err::kCrtlTxWarning)) != 0) {
      *state = CanBusState::kErrorWarning;
    } else if ((c & can_err::kCrtlActive) != 0) {
      *state = CanBusState::kErrorActive;
    }
  }
  if ((cls & can_err::kRestarted) != 0) *state = CanBusState::kErrorActive;
  if ((cls & can_err::kBusOff) != 0) {
    if (*state != CanBusState::kBusOff) ++stats->bus_off_events;
    *state = CanBusState::kBusOff;
  }
}

/// CAN bus. Receive and send may be called from different threads.
class CanBus {
 public:
  virtual ~CanBus() = default;
  /// Sends one frame, waiting at most `timeout_us` for room. @return kOk, kTimeout, kBusOff,
  /// kIoError, or kDisconnected when a connection-oriented substitute transport lost its peer.
  virtual Status send(const CanFrame& frame, uint32_t timeout_us) = 0;
  /// Receives one frame (stamped) within `timeout_us`. @return kOk, kTimeout, kDisconnected,
  /// kIoError. Error frames are delivered too (is_error()), so the caller sees bus trouble in
  /// order.
  virtual Status receive(CanFrame* out, uint32_t timeout_us) = 0;
  virtual CanBusState state() const = 0;
  virtual CanBusStats stats() const = 0;
};

}  // namespace poleslam::hal
