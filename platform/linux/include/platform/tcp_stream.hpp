// platform/tcp_stream.hpp: hal::ByteStream over a TCP client connection.
#pragma once

#include <cstdint>
#include <string>
#include <utility>

#include "hal/byte_stream.hpp"
#include "platform/unique_fd.hpp"

namespace poleslam::platform {

/// Non-blocking TCP client (TCP_NODELAY, SO_KEEPALIVE) driven by poll(). connect() waits at
/// most connect_timeout_us. A peer close or reset closes the socket and reports kDisconnected;
/// reconnect() makes a new connection. SIGPIPE is never raised (MSG_NOSIGNAL).
/// Threading: one reader and one writer at most; connect/close/reconnect not concurrently.
class TcpStream final : public hal::ByteStream {
 public:
  TcpStream(std::string host, uint16_t port, uint32_t connect_timeout_us = 1000000)
      : host_(std::move(host)), port_(port), connect_timeout_us_(connect_timeout_us) {}
  /// @return kOk; kTimeout (no answer in time); kDisconnected (refused / unreachable);
  ///         kInvalidArgument (host does not resolve); kIoError (socket calls failed).
  hal::Status connect();
  void close() { fd_.reset(); }
  bool is_open() const { return fd_.valid(); }
  int last_errno() const { return errno_; }

  int32_t read(uint8_t* dst, size_t max_len, uint32_t timeout_us) override;
  hal::Status write(const uint8_t* src, size_t len, uint32_t timeout_us) override;
  hal::Status reconnect() override;

 private:
  hal::Status fail(int err, hal::Status s);
  std::string host_;
  uint16_t port_;
  uint32_t connect_timeout_us_;
  UniqueFd fd_;
  int errno_ = 0;
};

}  // namespace poleslam::platform
