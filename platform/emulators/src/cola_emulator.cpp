// Emulated SICK CoLa A/B scanner (LMS1xx / TiM style) on a loopback TCP port.
#include <arpa/inet.h>
#include <errno.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "emulators/sick_emulators.hpp"
#include "platform/pty.hpp"
#include "platform/unique_fd.hpp"
#include "sick_emulator_io.hpp"
#include "sick_lidar/cola.hpp"

namespace poleslam::emulators {

namespace sick = drivers::sick;

struct ColaEmulator::Impl {
  platform::UniqueFd listen_fd;
  platform::UniqueFd client;
  sick::ColaAFramer fa;
  sick::ColaBFramer fb;
  bool variant_known = false;
  bool ascii = false;
  bool streaming = false;
  uint16_t telegram_counter = 0;
  uint16_t scan_counter = 0;
  uint64_t epoch_us = 0;
  uint64_t next_scan_us = 0;
  uint64_t silent_until_us = 0;
  hal::ScanFrame frame;
  uint8_t payload[40000];
  uint8_t tx[40016];
  detail::Rng rng;
};

ColaEmulator::ColaEmulator(ScanSource& source, Options opt) : SickEmulatorBase(source), opt_(opt) {}

ColaEmulator::~ColaEmulator() {
  stop();
}

hal::Status ColaEmulator::start() {
  if (running_.load()) return hal::Status::kNotReady;
  impl_ = new Impl();
  platform::UniqueFd fd(::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
  const int one = 1;
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = 0;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t al = sizeof(a);
  if (!fd.valid() || ::setsockopt(fd.get(), SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one)) != 0 ||
      ::bind(fd.get(), reinterpret_cast<sockaddr*>(&a), sizeof(a)) != 0 ||
      ::listen(fd.get(), 4) != 0 ||
      ::getsockname(fd.get(), reinterpret_cast<sockaddr*>(&a), &al) != 0) {
    delete impl_;
    impl_ = nullptr;
    return hal::Status::kIoError;
  }
  port_ = ntohs(a.sin_port);
  impl_->listen_fd = std::move(fd);
  impl_->epoch_us = platform::monotonic_us();
  start_thread([this] { run(); });
  return hal::Status::kOk;
}

void ColaEmulator::stop() {
  if (!stop_thread()) return;
  delete impl_;
  impl_ = nullptr;
}

void ColaEmulator::run() {
  Impl& m = *impl_;
  uint8_t rx[2048];
  auto send_payload = [&](const char* text, const uint8_t* bin, size_t bin_len) {
    // text: the command words; bin: CoLa B parameter bytes; CoLa A appends " <hex>" of each.
    size_t n = std::strlen(text);
    std::memcpy(m.payload, text, n);
    if (m.ascii) {
      for (size_t i = 0; i < bin_len; ++i)
        n += static_cast<size_t>(std::snprintf(reinterpret_cast<char*>(m.payload) + n,
                                               sizeof(m.payload) - n, " %X", bin[i]));
    } else {
      m.payload[n++] = ' ';
      std::memcpy(m.payload + n, bin, bin_len);
      n += bin_len;
    }
    const size_t tn = m.ascii ? sick::frame_cola_a(m.payload, n, m.tx, sizeof(m.tx))
                              : sick::frame_cola_b(m.payload, n, m.tx, sizeof(m.tx));
    (void)detail::write_all(m.client.get(), m.tx, tn, 200);
  };
  auto send_scan = [&](const char* type, bool with_faults) {
    if (!source_.next_scan(&m.frame)) return;
    const uint32_t skip = faults.skip_scans.exchange(0);
    m.scan_counter = static_cast<uint16_t>(m.scan_counter + 1 + skip);
    m.telegram_counter = static_cast<uint16_t>(m.telegram_counter + 1 + skip);
    LmdCounters c;
    c.scan_counter = m.scan_counter;
    c.telegram_counter = m.telegram_counter;
    const uint64_t now = platform::monotonic_us();
    c.time_since_startup_us =
        static_cast<uint32_t>(opt_.device_clock_start_us + (now - m.epoch_us));
    c.time_of_transmission_us = c.time_since_startup_us + 400;
    c.scan_frequency = opt_.scan_period_us > 0 ? 100000000u / opt_.scan_period_us : 0;
    const size_t pn =
        encode_lmdscandata_payload(m.ascii, type, m.frame, c, m.payload, sizeof(m.payload));
    const size_t tn = m.ascii ? sick::frame_cola_a(m.payload, pn, m.tx, sizeof(m.tx))
                              : sick::frame_cola_b(m.payload, pn, m.tx, sizeof(m.tx));
    if (tn == 0) return;
    const size_t corrupt_at = m.ascii ? 1 + std::strlen("sSN LMDscandata ") : tn - 1;
    bool ok = with_faults ? detail::send_telegram(m.client.get(), m.tx, tn, true, corrupt_at,
                                                  m.ascii, faults, m.rng)
                          : detail::write_all(m.client.get(), m.tx, tn, 200);
    if (ok) stats.scans_sent++;
  };
  auto handle = [&](const uint8_t* p, size_t n) {
    sick::ColaMessage msg;
    if (sick::parse_cola_message(p, n, &msg) != hal::Status::kOk) {
      stats.bad_commands++;
      return;
    }
    const sick::ColaVariant v = m.ascii ? sick::ColaVariant::kA : sick::ColaVariant::kB;
    if (std::strcmp(msg.type, "sMN") == 0 && std::strcmp(msg.name, "SetAccessMode") == 0) {
      uint32_t pw = 0;
      bool ok = false;
      if (!m.ascii && msg.params_len == 5) {
        pw = (static_cast<uint32_t>(msg.params[1]) << 24) |
             (static_cast<uint32_t>(msg.params[2]) << 16) |
             (static_cast<uint32_t>(msg.params[3]) << 8) | msg.params[4];
        ok = true;
      } else if (m.ascii) {
        const char* sp = static_cast<const char*>(std::memchr(msg.params, ' ', msg.params_len));
        if (sp != nullptr) {
          char buf[16] = {};
          const size_t l = msg.params_len -
                           static_cast<size_t>(sp + 1 - reinterpret_cast<const char*>(msg.params));
          if (l < sizeof(buf)) {
            std::memcpy(buf, sp + 1, l);
            pw = static_cast<uint32_t>(std::strtoul(buf, nullptr, 16));
            ok = true;
          }
        }
      }
      stats.commands++;
      const uint8_t r = ok && pw == opt_.password_hash ? 1 : 0;
      send_payload("sAN SetAccessMode", &r, 1);
      return;
    }
    if (std::strcmp(msg.type, "sEN") == 0 && std::strcmp(msg.name, "LMDscandata") == 0) {
      uint32_t on = 0;
      if (sick::cola_first_param(v, msg, &on) == hal::Status::kOk && on <= 1) {
        stats.commands++;
        m.streaming = on == 1;
        m.next_scan_us = platform::monotonic_us() + opt_.scan_period_us;
        const uint8_t r = static_cast<uint8_t>(on);
        send_payload("sEA LMDscandata", &r, 1);
        return;
      }
    }
    if (std::strcmp(msg.type, "sRN") == 0 && std::strcmp(msg.name, "LMDscandata") == 0) {
      stats.commands++;
      send_scan("sRA", false);
      return;
    }
    stats.bad_commands++;
    const uint8_t err[2] = {0x00, 0x01};  // sopas error 1: access denied / unknown
    send_payload("sFA", m.ascii ? err + 1 : err, m.ascii ? 1 : 2);
  };

  while (running_.load()) {
    if (!m.client.valid()) {
      faults.disconnect = false;
      if (platform::poll_readable(m.listen_fd.get(), 10000) <= 0) continue;
      const int c = ::accept4(m.listen_fd.get(), nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
      if (c < 0) continue;
      m.client.reset(c);
      m.fa.reset();
      m.fb.reset();
      m.streaming = false;
      m.variant_known = opt_.variant != Variant::kAuto;
      m.ascii = opt_.variant == Variant::kA;
      stats.connections++;
      continue;
    }
    if (faults.disconnect.exchange(false)) {
      m.client.reset();
      stats.disconnects++;
      continue;
    }
    const uint64_t now = platform::monotonic_us();
    uint64_t wait = 5000;
    if (m.streaming && m.next_scan_us > now && m.next_scan_us - now < wait)
      wait = m.next_scan_us - now;
    if (m.streaming && m.next_scan_us <= now) wait = 0;
    if (platform::poll_readable(m.client.get(), static_cast<uint32_t>(wait)) > 0) {
      const ssize_t n = ::recv(m.client.get(), rx, sizeof(rx), MSG_DONTWAIT);
      if (n == 0 || (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR)) {
        m.client.reset();  // the driver went away
        continue;
      }
      if (n > 0 && !m.variant_known) {
        // The first frame start decides: 02 02 02 02 is CoLa B, 02 followed by a command
        // letter is CoLa A (a B header fed to an A framer would look like a torn A telegram).
        for (ssize_t i = 0; i + 1 < n && !m.variant_known; ++i) {
          if (rx[i] != 0x02) continue;
          if (i + 3 < n && rx[i + 1] == 0x02 && rx[i + 2] == 0x02 && rx[i + 3] == 0x02) {
            m.variant_known = true;
            m.ascii = false;
          } else if (rx[i + 1] == 's') {
            m.variant_known = true;
            m.ascii = true;
          }
        }
      }
      for (int pass = 0; n > 0 && m.variant_known && pass < 2; ++pass) {
        const bool use_a = pass == 0;
        if (use_a != m.ascii) continue;
        const uint8_t* p = rx;
        size_t len = static_cast<size_t>(n);
        for (;;) {
          const sick::FrameEvent ev = use_a ? m.fa.feed(&p, &len) : m.fb.feed(&p, &len);
          if (ev == sick::FrameEvent::kNeedMore) break;
          if (ev == sick::FrameEvent::kRejected) stats.bad_commands++;
          if (ev != sick::FrameEvent::kTelegram) continue;
          const sick::TelegramView t = use_a ? m.fa.telegram() : m.fb.telegram();
          handle(t.data, t.size);
        }
      }
    }
    const uint64_t t_now = platform::monotonic_us();
    if (!m.streaming || !m.client.valid() || t_now < m.next_scan_us) continue;
    m.next_scan_us += opt_.scan_period_us;
    if (m.next_scan_us < t_now) m.next_scan_us = t_now + opt_.scan_period_us;
    const uint32_t silence = faults.silence_ms.exchange(0);
    if (silence > 0) m.silent_until_us = t_now + static_cast<uint64_t>(silence) * 1000u;
    if (t_now < m.silent_until_us) continue;
    send_scan("sSN", true);
  }
}

}  // namespace poleslam::emulators
