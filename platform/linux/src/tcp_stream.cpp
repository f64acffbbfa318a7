#include "platform/tcp_stream.hpp"

#include <errno.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/types.h>
#include <unistd.h>

#include <cstdio>

#include "platform/pty.hpp"

namespace poleslam::platform {

using hal::Status;

namespace {
int poll_ms(uint64_t deadline) {
  const uint64_t now = monotonic_us();
  return deadline > now ? static_cast<int>((deadline - now + 999) / 1000) : 0;
}
}  // namespace

Status TcpStream::fail(int err, Status s) {
  errno_ = err;
  if (s == Status::kDisconnected) fd_.reset();
  return s;
}

Status TcpStream::connect() {
  fd_.reset();
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_NUMERICSERV;
  char port[8];
  std::snprintf(port, sizeof(port), "%u", static_cast<unsigned>(port_));
  addrinfo* res = nullptr;
  const int g = ::getaddrinfo(host_.c_str(), port, &hints, &res);
  if (g != 0 || res == nullptr) return fail(EINVAL, Status::kInvalidArgument);
  UniqueFd fd(::socket(res->ai_family, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
  if (!fd.valid()) {
    const int e = errno;
    ::freeaddrinfo(res);
    return fail(e, Status::kIoError);
  }
  const int one = 1;
  if (::setsockopt(fd.get(), IPPROTO_TCP, TCP_NODELAY, &one, sizeof(one)) != 0 ||
      ::setsockopt(fd.get(), SOL_SOCKET, SO_KEEPALIVE, &one, sizeof(one)) != 0) {
    const int e = errno;
    ::freeaddrinfo(res);
    return fail(e, Status::kIoError);
  }
  const int c = ::connect(fd.get(), res->ai_addr, res->ai_addrlen);
  const int ce = errno;
  ::freeaddrinfo(res);
  if (c != 0 && ce != EINPROGRESS && ce != EINTR)
    return fail(ce, ce == ECONNREFUSED || ce == ENETUNREACH || ce == EHOSTUNREACH
                        ? Status::kDisconnected
                        : Status::kIoError);
  if (c != 0) {
    const uint64_t deadline = monotonic_us() + connect_timeout_us_;
    for (;;) {
      pollfd p{fd.get(), POLLOUT, 0};
      const int r = ::poll(&p, 1, poll_ms(deadline));
      if (r < 0 && errno == EINTR) continue;
      if (r < 0) return fail(errno, Status::kIoError);
      if (r == 0) return fail(ETIMEDOUT, Status::kTimeout);
      break;
    }
    int so_error = 0;
    socklen_t l = sizeof(so_error);
    if (::getsockopt(fd.get(), SOL_SOCKET, SO_ERROR, &so_error, &l) != 0)
      return fail(errno, Status::kIoError);
    if (so_error != 0) return fail(so_error, Status::kDisconnected);
  }
  fd_ = std::move(fd);
  return Status::kOk;
}

Status TcpStream::reconnect() {
  fd_.reset();
  return connect();
}

int32_t TcpStream::read(uint8_t* dst, size_t max_len, uint32_t timeout_us) {
  if (!fd_.valid()) return hal::read_error_code(Status::kDisconnected);
  if (dst == nullptr || max_len == 0) return hal::read_error_code(Status::kInvalidArgument);
  if (max_len > 0x7FFFFFFF) max_len = 0x7FFFFFFF;
  const uint64_t deadline = monotonic_us() + timeout_us;
  for (;;) {
    const ssize_t n = ::recv(fd_.get(), dst, max_len, MSG_DONTWAIT);
    if (n > 0) return static_cast<int32_t>(n);
    if (n == 0) return hal::read_error_code(fail(ECONNRESET, Status::kDisconnected));
    if (errno == EINTR) continue;
    if (errno != EAGAIN && errno != EWOULDBLOCK)
      return hal::read_error_code(fail(errno, Status::kDisconnected));
    pollfd p{fd_.get(), POLLIN, 0};
    const int r = ::poll(&p, 1, poll_ms(deadline));
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) return hal::read_error_code(fail(errno, Status::kIoError));
    if (r == 0) return 0;
    // POLLHUP/POLLERR: the next recv() reports 0 or the error.
  }
}

Status TcpStream::write(const uint8_t* src, size_t len, uint32_t timeout_us) {
  if (!fd_.valid()) return Status::kDisconnected;
  if (src == nullptr && len > 0) return Status::kInvalidArgument;
  const uint64_t deadline = monotonic_us() + timeout_us;
  size_t done = 0;
  while (done < len) {
    const ssize_t n = ::send(fd_.get(), src + done, len - done, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n > 0) {
      done += static_cast<size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK) return fail(errno, Status::kDisconnected);
    pollfd p{fd_.get(), POLLOUT, 0};
    const int r = ::poll(&p, 1, poll_ms(deadline));
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) return fail(errno, Status::kIoError);
    if (r == 0) return fail(ETIMEDOUT, Status::kTimeout);
  }
  return Status::kOk;
}

}  // namespace poleslam::platform
