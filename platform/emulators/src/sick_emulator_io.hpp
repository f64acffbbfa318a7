// Internal helpers of the SICK emulators: fault-aware writes on non-blocking fds.
#pragma once

#include <cstddef>
#include <cstdint>

#include "emulators/sick_emulators.hpp"

namespace poleslam::emulators::detail {

/// Writes all bytes (poll for room, EINTR/EAGAIN handled). @return false if the peer is gone
/// or nothing could be written within timeout_ms.
bool write_all(int fd, const uint8_t* p, size_t n, int timeout_ms);

/// Small deterministic generator for fault patterns.
struct Rng {
  uint32_t s = 0x9E3779B9u;
  uint32_t next() {
    s ^= s << 13;
    s ^= s >> 17;
    s ^= s << 5;
    return s;
  }
};

/// Sends one telegram applying the pending faults. `corrupt_at` is the byte index a checksum
/// fault changes (XOR with 0x5A; for CoLa A the emulator passes a digit position and the byte
/// becomes 'G', which no hex token may hold). @return false if the peer is gone.
bool send_telegram(int fd, uint8_t* tel, size_t n, bool is_scan, size_t corrupt_at, bool ascii,
                   SickFaults& f, Rng& rng);

/// Consumes one unit of an atomic counter if non-zero.
bool take(std::atomic<uint32_t>& c);

}  // namespace poleslam::emulators::detail
