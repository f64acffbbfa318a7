// platform/pty.hpp: pseudo-terminal pairs for device emulators and transport tests.
#pragma once

#include <cstdint>
#include <string>

#include "hal/status.hpp"
#include "platform/unique_fd.hpp"

namespace poleslam::platform {

/// A pty: the master side (the emulated device), the slave path (what the driver opens), and
/// one slave fd held open so the line's raw termios survives driver reconnects and the master
/// never sees EIO while no driver has the slave open.
struct PtyPair {
  UniqueFd master;      ///< non-blocking, close-on-exec
  UniqueFd slave_hold;  ///< raw mode (cfmakeraw) applied here
  std::string slave_path;
};

/// posix_openpt + grantpt + unlockpt + ptsname_r, slave opened and put in raw mode.
/// @return kOk, or kIoError (errno in *err if not null) / kUnsupported (no ptys here).
hal::Status open_pty(PtyPair* out, int* err = nullptr);

/// Waits until fd is readable (or has hung up). EINTR restarted with the remaining time.
/// @return 1 readable, 0 timeout, -1 error (errno set).
int poll_readable(int fd, uint32_t timeout_us);

/// Microseconds of CLOCK_MONOTONIC (for deadlines inside platform code).
uint64_t monotonic_us();

}  // namespace poleslam::platform
