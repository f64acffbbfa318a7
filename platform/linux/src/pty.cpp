#include "platform/pty.hpp"

#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <stdlib.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

namespace poleslam::platform {

uint64_t monotonic_us() {
  timespec ts{};
  if (::clock_gettime(CLOCK_MONOTONIC, &ts) != 0) return 0;
  return static_cast<uint64_t>(ts.tv_sec) * 1000000u + static_cast<uint64_t>(ts.tv_nsec) / 1000u;
}

int poll_readable(int fd, uint32_t timeout_us) {
  const uint64_t deadline = monotonic_us() + timeout_us;
  for (;;) {
    const uint64_t now = monotonic_us();
    const uint64_t left = deadline > now ? deadline - now : 0;
    pollfd p{fd, POLLIN, 0};
    const int r = ::poll(&p, 1, static_cast<int>((left + 999) / 1000));
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) return -1;
    if (r == 0) return 0;
    return 1;
  }
}

hal::Status open_pty(PtyPair* out, int* err) {
  auto fail = [err](hal::Status s) {
    if (err) *err = errno;
    return s;
  };
  UniqueFd master(::posix_openpt(O_RDWR | O_NOCTTY | O_CLOEXEC));
  if (!master.valid())
    return fail(errno == ENOENT ? hal::Status::kUnsupported : hal::Status::kIoError);
  if (::grantpt(master.get()) != 0) return fail(hal::Status::kIoError);
  if (::unlockpt(master.get()) != 0) return fail(hal::Status::kIoError);
  char name[128];
  if (::ptsname_r(master.get(), name, sizeof(name)) != 0) return fail(hal::Status::kIoError);
  UniqueFd slave(::open(name, O_RDWR | O_NOCTTY | O_CLOEXEC | O_NONBLOCK));
  if (!slave.valid()) return fail(hal::Status::kIoError);
  termios tio{};
  if (::tcgetattr(slave.get(), &tio) != 0) return fail(hal::Status::kIoError);
  ::cfmakeraw(&tio);
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  if (::tcsetattr(slave.get(), TCSANOW, &tio) != 0) return fail(hal::Status::kIoError);
  const int fl = ::fcntl(master.get(), F_GETFL);
  if (fl < 0 || ::fcntl(master.get(), F_SETFL, fl | O_NONBLOCK) != 0)
    return fail(hal::Status::kIoError);
  out->master = std::move(master);
  out->slave_hold = std::move(slave);
  out->slave_path = name;
  return hal::Status::kOk;
}

}  // namespace poleslam::platform
