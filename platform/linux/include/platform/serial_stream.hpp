// platform/serial_stream.hpp: hal::ByteStream over a termios serial port (or a pty slave).
#pragma once

#include <cstdint>
#include <string>
#include <utility>

#include "hal/byte_stream.hpp"
#include "platform/unique_fd.hpp"

namespace poleslam::platform {

/// Raw 8N1 serial line, no flow control, non-blocking fd driven by poll().
/// Speeds: 9600, 19200, 38400, 500000 (B500000; Linux only) — others give kInvalidArgument.
/// Threading: one reader and one writer thread at most (hal::ByteStream contract); open(),
/// close(), reconnect() and set_baud_rate() must not race with read/write.
/// Errors: every system call is checked; last_errno() keeps the errno of the last failure.
/// A hung-up line (EIO, POLLHUP: cable/USB adapter gone, pty master closed) closes the fd and
/// reports kDisconnected; reconnect() reopens the same path at the current speed.
class SerialStream final : public hal::ByteStream {
 public:
  SerialStream(std::string path, uint32_t baud) : path_(std::move(path)), baud_(baud) {}
  /// Opens and configures the port. @return kOk, kInvalidArgument (speed), kDisconnected
  /// (path missing), kIoError (not a tty or termios refused).
  hal::Status open();
  void close() { fd_.reset(); }
  bool is_open() const { return fd_.valid(); }
  int last_errno() const { return errno_; }
  uint32_t baud() const { return baud_; }

  int32_t read(uint8_t* dst, size_t max_len, uint32_t timeout_us) override;
  hal::Status write(const uint8_t* src, size_t len, uint32_t timeout_us) override;
  /// Waits until queued output has left at the old speed (tcdrain), then switches.
  hal::Status set_baud_rate(uint32_t baud) override;
  hal::Status reconnect() override;

 private:
  hal::Status configure(int fd, uint32_t baud);
  hal::Status fail(int err, hal::Status s);
  std::string path_;
  uint32_t baud_;
  UniqueFd fd_;
  int errno_ = 0;
};

}  // namespace poleslam::platform
