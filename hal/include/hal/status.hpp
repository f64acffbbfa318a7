// hal/status.hpp: the one result vocabulary of hal, drivers and platform.
//
// Runtime outcomes (timeouts, bad checksums, a vanished device) are Status values and never
// exceptions. Contract violations (null pointers, wrong lifecycle state) are programming errors
// and are reported as kInvalidArgument / kNotReady so that release builds recover.
#pragma once

#include <cstdint>

namespace poleslam::hal {

enum class Status : int32_t {
  kOk = 0,
  kTimeout,          ///< nothing arrived before the deadline (not an error by itself)
  kWouldBlock,       ///< non-blocking call had nothing to do
  kBadChecksum,      ///< CRC / XOR checksum mismatch
  kMalformed,        ///< bytes do not form a valid message
  kUnsupported,      ///< valid message of a kind we do not handle
  kOverflow,         ///< a fixed buffer or capacity would be exceeded
  kIoError,          ///< a system call failed (errno kept by the transport)
  kDisconnected,     ///< peer closed / device vanished; the owner may reconnect
  kNotReady,         ///< called in the wrong lifecycle state
  kInvalidArgument,  ///< caller passed something out of contract
  kBusOff,           ///< CAN controller is bus-off
  kNak,              ///< device refused a command
  kStale,            ///< data too old to be used
};

/// Short, stable, human-readable name for logs and JSON ("ok", "timeout", ...).
constexpr const char* to_string(Status s) {
  switch (s) {
    case Status::kOk:
      return "ok";
    case Status::kTimeout:
      return "timeout";
    case Status::kWouldBlock:
      return "would_block";
    case Status::kBadChecksum:
      return "bad_checksum";
    case Status::kMalformed:
      return "malformed";
    case Status::kUnsupported:
      return "unsupported";
    case Status::kOverflow:
      return "overflow";
    case Status::kIoError:
      return "io_error";
    case Status::kDisconnected:
      return "disconnected";
    case Status::kNotReady:
      return "not_ready";
    case Status::kInvalidArgument:
      return "invalid_argument";
    case Status::kBusOff:
      return "bus_off";
    case Status::kNak:
      return "nak";
    case Status::kStale:
      return "stale";
  }
  return "unknown";
}

/// A value or the Status explaining why there is none. Trivially small; no exceptions.
template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : value_(value), status_(Status::kOk) {}  // NOLINT: implicit by design
  Result(Status s) : value_(), status_(s) {}                // NOLINT: implicit by design
  bool ok() const { return status_ == Status::kOk; }
  Status status() const { return status_; }
  const T& value() const { return value_; }
  T& value() { return value_; }

 private:
  T value_;
  Status status_;
};

}  // namespace poleslam::hal
