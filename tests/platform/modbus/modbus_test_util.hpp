// Helpers for the Modbus server tests: a server on 127.0.0.1 with a kernel-chosen port, and a
// raw TCP client with bounded waits (every socket closed by RAII on every path).
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <string>
#include <thread>
#include <vector>

#include "modbus_server/pose_server.hpp"
#include "platform/unique_fd.hpp"

namespace poleslam::test::modbus {

namespace pm = poleslam::platform::modbus;

inline pm::ServerConfig local_config() {
  pm::ServerConfig cfg;
  cfg.bind_address = "127.0.0.1";
  cfg.port = 0;  // a free port per test: parallel ctest runs never collide
  return cfg;
}

inline int64_t now_ms() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1000 + ts.tv_nsec / 1000000;
}

/// Polls `pred` every millisecond for up to `timeout_ms`. @return the last result.
template <typename Pred>
bool wait_until(Pred pred, int timeout_ms = 2000) {
  const int64_t end = now_ms() + timeout_ms;
  while (!pred()) {
    if (now_ms() > end) return pred();
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

/// Blocking-with-deadline raw TCP client on 127.0.0.1.
class RawClient {
 public:
  explicit RawClient(uint16_t port) {
    platform::UniqueFd fd(::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0));
    if (!fd.valid()) return;
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (::connect(fd.get(), reinterpret_cast<sockaddr*>(&a), sizeof(a)) != 0) return;
    const int one = 1;
    if (::setsockopt(fd.get(), IPPROTO_TCP, TCP_NODELAY, &one, sizeof(one)) != 0) return;
    fd_ = std::move(fd);
  }
  bool connected() const { return fd_.valid(); }

  bool send_bytes(const std::vector<uint8_t>& bytes) {
    size_t off = 0;
    while (off < bytes.size()) {
      const ssize_t n = ::send(fd_.get(), bytes.data() + off, bytes.size() - off, MSG_NOSIGNAL);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) return false;
      off += static_cast<size_t>(n);
    }
    return true;
  }

  /// Reads exactly `n` bytes within `timeout_ms`. @return bytes read (fewer on EOF/timeout);
  /// *eof is set when the peer closed the connection.
  std::vector<uint8_t> recv_bytes(size_t n, int timeout_ms = 2000, bool* eof = nullptr) {
    std::vector<uint8_t> out;
    if (eof != nullptr) *eof = false;
    const int64_t end = now_ms() + timeout_ms;
    while (out.size() < n) {
      const int64_t left = end - now_ms();
      if (left <= 0) break;
      pollfd p{fd_.get(), POLLIN, 0};
      const int rc = ::poll(&p, 1, static_cast<int>(left));
      if (rc < 0 && errno == EINTR) continue;
      if (rc <= 0) break;
      uint8_t buf[512];
      const size_t want = std::min(sizeof(buf), n - out.size());
      const ssize_t r = ::recv(fd_.get(), buf, want, 0);
      if (r < 0 && errno == EINTR) continue;
      if (r <= 0) {  // orderly close (0) or reset (-1): either way the server dropped us
        if (eof != nullptr) *eof = true;
        break;
      }
      out.insert(out.end(), buf, buf + r);
    }
    return out;
  }

  /// True when the server closes the connection within `timeout_ms` (no data expected).
  bool closed_by_peer(int timeout_ms = 2000) {
    bool eof = false;
    const std::vector<uint8_t> got = recv_bytes(1, timeout_ms, &eof);
    return eof && got.empty();
  }

  void close() { fd_.reset(); }

 private:
  platform::UniqueFd fd_;
};

/// Builds an MBAP-framed request: transaction id, protocol 0, length, unit id 1, then `pdu`.
inline std::vector<uint8_t> adu(uint16_t tid, const std::vector<uint8_t>& pdu, uint8_t unit = 1) {
  const uint16_t len = static_cast<uint16_t>(pdu.size() + 1);
  std::vector<uint8_t> out(7 + pdu.size(), 0);
  out[0] = static_cast<uint8_t>(tid >> 8);
  out[1] = static_cast<uint8_t>(tid & 0xFF);
  out[4] = static_cast<uint8_t>(len >> 8);
  out[5] = static_cast<uint8_t>(len & 0xFF);
  out[6] = unit;
  for (size_t i = 0; i < pdu.size(); ++i) out[7 + i] = pdu[i];
  return out;
}

inline std::vector<uint8_t> read_pdu(uint8_t fc, uint16_t addr, uint16_t qty) {
  return {fc, static_cast<uint8_t>(addr >> 8), static_cast<uint8_t>(addr & 0xFF),
          static_cast<uint8_t>(qty >> 8), static_cast<uint8_t>(qty & 0xFF)};
}

}  // namespace poleslam::test::modbus
