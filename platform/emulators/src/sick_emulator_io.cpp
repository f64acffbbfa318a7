#include "sick_emulator_io.hpp"

#include <errno.h>
#include <poll.h>
#include <unistd.h>

#include <chrono>
#include <thread>

namespace poleslam::emulators::detail {

bool take(std::atomic<uint32_t>& c) {
  uint32_t v = c.load();
  while (v > 0) {
    if (c.compare_exchange_weak(v, v - 1)) return true;
  }
  return false;
}

bool write_all(int fd, const uint8_t* p, size_t n, int timeout_ms) {
  size_t done = 0;
  while (done < n) {
    const ssize_t w = ::write(fd, p + done, n - done);
    if (w > 0) {
      done += static_cast<size_t>(w);
      continue;
    }
    if (w < 0 && errno == EINTR) continue;
    if (w < 0 && errno != EAGAIN && errno != EWOULDBLOCK) return false;
    pollfd pf{fd, POLLOUT, 0};
    const int r = ::poll(&pf, 1, timeout_ms);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return false;
    if (pf.revents & (POLLERR | POLLNVAL)) return false;
  }
  return true;
}

bool send_telegram(int fd, uint8_t* tel, size_t n, bool is_scan, size_t corrupt_at, bool ascii,
                   SickFaults& f, Rng& rng) {
  if (take(f.garbage)) {
    uint8_t junk[64];
    const size_t k = 1 + rng.next() % sizeof(junk);
    // Junk never holds STX (0x02), so a test can predict the framer's counts exactly.
    for (size_t i = 0; i < k; ++i) {
      uint8_t b = static_cast<uint8_t>(rng.next());
      if (b == 0x02 || b == 0x03 || b == 0x06 || b == 0x15) b = 0x55;
      junk[i] = b;
    }
    if (!write_all(fd, junk, k, 200)) return false;
  }
  uint8_t saved = 0;
  const bool corrupt = is_scan && corrupt_at < n && take(f.bad_checksum);
  if (corrupt) {
    saved = tel[corrupt_at];
    tel[corrupt_at] = ascii ? static_cast<uint8_t>('G') : static_cast<uint8_t>(saved ^ 0x5A);
  }
  bool ok = true;
  if (take(f.torn)) {
    size_t done = 0;
    while (ok && done < n) {
      // 1..7 bytes for the first pieces (header torn), then up to 200: a telegram arrives in
      // about 10-20 reads, so tearing never starves the driver's watchdog.
      const size_t piece = done < 16 ? 1 + rng.next() % 7 : 1 + rng.next() % 200;
      const size_t k = n - done < piece ? n - done : piece;
      ok = write_all(fd, tel + done, k, 200);
      done += k;
      if (done < n) std::this_thread::sleep_for(std::chrono::microseconds(100));
    }
  } else {
    ok = write_all(fd, tel, n, 200);
  }
  if (corrupt) tel[corrupt_at] = saved;
  return ok;
}

}  // namespace poleslam::emulators::detail
