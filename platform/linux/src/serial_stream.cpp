#include "platform/serial_stream.hpp"

#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include "platform/pty.hpp"

namespace poleslam::platform {

using hal::Status;

namespace {
bool speed_for(uint32_t baud, speed_t* s) {
  switch (baud) {
    case 9600:
      *s = B9600;
      return true;
    case 19200:
      *s = B19200;
      return true;
    case 38400:
      *s = B38400;
      return true;
#ifdef B500000
    case 500000:
      *s = B500000;
      return true;
#endif
    default:
      return false;
  }
}
int poll_ms(uint64_t deadline) {
  const uint64_t now = monotonic_us();
  return deadline > now ? static_cast<int>((deadline - now + 999) / 1000) : 0;
}
}  // namespace

Status SerialStream::fail(int err, Status s) {
  errno_ = err;
  if (s == Status::kDisconnected) fd_.reset();
  return s;
}

Status SerialStream::configure(int fd, uint32_t baud) {
  speed_t sp{};
  if (!speed_for(baud, &sp)) return Status::kInvalidArgument;
  termios tio{};
  if (::tcgetattr(fd, &tio) != 0) return fail(errno, Status::kIoError);
  ::cfmakeraw(&tio);
  tio.c_cflag |= CLOCAL | CREAD | CS8;
  tio.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | PARENB | CRTSCTS);
  tio.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  if (::cfsetispeed(&tio, sp) != 0 || ::cfsetospeed(&tio, sp) != 0)
    return fail(errno, Status::kInvalidArgument);
  if (::tcsetattr(fd, TCSADRAIN, &tio) != 0) return fail(errno, Status::kIoError);
  // tcsetattr succeeds if any change applied: read back to see the speed really took.
  termios check{};
  if (::tcgetattr(fd, &check) != 0) return fail(errno, Status::kIoError);
  if (::cfgetospeed(&check) != sp) return fail(EINVAL, Status::kIoError);
  baud_ = baud;
  return Status::kOk;
}

Status SerialStream::open() {
  fd_.reset();
  speed_t sp{};
  if (!speed_for(baud_, &sp)) return fail(EINVAL, Status::kInvalidArgument);
  int fd = -1;
  do {
    fd = ::open(path_.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  } while (fd < 0 && errno == EINTR);
  if (fd < 0) {
    const int e = errno;
    return fail(e, (e == ENOENT || e == ENXIO || e == ENODEV || e == EIO) ? Status::kDisconnected
                                                                          : Status::kIoError);
  }
  UniqueFd holder(fd);
  if (!::isatty(fd)) return fail(ENOTTY, Status::kIoError);
  const Status s = configure(fd, baud_);
  if (s != Status::kOk) return s;
  if (::tcflush(fd, TCIOFLUSH) != 0) return fail(errno, Status::kIoError);
  fd_ = std::move(holder);
  return Status::kOk;
}

Status SerialStream::reconnect() {
  fd_.reset();
  return open();
}

int32_t SerialStream::read(uint8_t* dst, size_t max_len, uint32_t timeout_us) {
  if (!fd_.valid()) return hal::read_error_code(Status::kDisconnected);
  if (dst == nullptr || max_len == 0) return hal::read_error_code(Status::kInvalidArgument);
  if (max_len > 0x7FFFFFFF) max_len = 0x7FFFFFFF;
  const uint64_t deadline = monotonic_us() + timeout_us;
  for (;;) {
    const ssize_t n = ::read(fd_.get(), dst, max_len);
    if (n > 0) return static_cast<int32_t>(n);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK)
      return hal::read_error_code(fail(errno, Status::kDisconnected));  // EIO: hung up
    pollfd p{fd_.get(), POLLIN, 0};
    const int r = ::poll(&p, 1, poll_ms(deadline));
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) return hal::read_error_code(fail(errno, Status::kIoError));
    if (r == 0) return 0;
    if ((p.revents & (POLLHUP | POLLERR | POLLNVAL)) && !(p.revents & POLLIN))
      return hal::read_error_code(fail(EIO, Status::kDisconnected));
    if (p.revents & POLLIN) {
      const ssize_t m = ::read(fd_.get(), dst, max_len);
      if (m > 0) return static_cast<int32_t>(m);
      if (m == 0) return hal::read_error_code(fail(EIO, Status::kDisconnected));  // EOF on hangup
      if (errno == EINTR || errno == EAGAIN || errno == EWOULDBLOCK) continue;
      return hal::read_error_code(fail(errno, Status::kDisconnected));
    }
  }
}

Status SerialStream::write(const uint8_t* src, size_t len, uint32_t timeout_us) {
  if (!fd_.valid()) return Status::kDisconnected;
  if (src == nullptr && len > 0) return Status::kInvalidArgument;
  const uint64_t deadline = monotonic_us() + timeout_us;
  size_t done = 0;
  while (done < len) {
    const ssize_t n = ::write(fd_.get(), src + done, len - done);
    if (n > 0) {
      done += static_cast<size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK) return fail(errno, Status::kDisconnected);
    if (monotonic_us() >= deadline) return fail(ETIMEDOUT, Status::kTimeout);
    pollfd p{fd_.get(), POLLOUT, 0};
    const int r = ::poll(&p, 1, poll_ms(deadline));
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) return fail(errno, Status::kIoError);
    if (r == 0) return fail(ETIMEDOUT, Status::kTimeout);
    if (p.revents & (POLLHUP | POLLERR | POLLNVAL)) return fail(EIO, Status::kDisconnected);
  }
  return Status::kOk;
}

Status SerialStream::set_baud_rate(uint32_t baud) {
  speed_t sp{};
  if (!speed_for(baud, &sp)) return Status::kInvalidArgument;
  if (!fd_.valid()) {
    baud_ = baud;  // applies at the next open()
    return Status::kDisconnected;
  }
  int r = 0;
  do {
    r = ::tcdrain(fd_.get());
  } while (r != 0 && errno == EINTR);
  if (r != 0) return fail(errno, errno == EIO ? Status::kDisconnected : Status::kIoError);
  return configure(fd_.get(), baud);
}

}  // namespace poleslam::platform
