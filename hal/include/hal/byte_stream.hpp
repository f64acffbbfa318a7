// hal/byte_stream.hpp: a byte transport (serial tty, TCP socket, pty, pipe).
#pragma once

#include <cstddef>
#include <cstdint>

#include "hal/status.hpp"

namespace poleslam::hal {

/// Byte transport. Owned by the platform layer; drivers hold a reference.
/// One reader thread and one writer thread may use it concurrently; not more.
class ByteStream {
 public:
  virtual ~ByteStream() = default;

  /// Reads up to `max_len` bytes, waiting at most `timeout_us` (0 = poll once).
  /// @return bytes read (> 0); 0 when nothing arrived in time; negative `Status` value
  ///         (-static_cast<int32_t>(Status::kDisconnected), ...) on failure.
  virtual int32_t read(uint8_t* dst, size_t max_len, uint32_t timeout_us) = 0;

  /// Writes all `len` bytes or fails. @return kOk, kTimeout, kDisconnected or kIoError.
  virtual Status write(const uint8_t* src, size_t len, uint32_t timeout_us) = 0;

  /// Changes the line speed (serial only). Transports without a line speed return kUnsupported.
  virtual Status set_baud_rate(uint32_t /*baud*/) { return Status::kUnsupported; }

  /// Closes the underlying device (if open) and opens it again (serial: the same path at the
  /// current line speed; TCP: a new connection). Called by device adapters after kDisconnected
  /// or a silent device; the adapter owns the back-off between calls.
  /// @return kOk when open again; kDisconnected / kTimeout / kIoError otherwise;
  ///         kUnsupported for transports that cannot reopen.
  virtual Status reconnect() { return Status::kUnsupported; }
};

/// Converts a negative `read()` result back into its Status.
constexpr Status read_error(int32_t n) {
  return static_cast<Status>(-n);
}
constexpr int32_t read_error_code(Status s) {
  return -static_cast<int32_t>(s);
}

}  // namespace poleslam::hal
