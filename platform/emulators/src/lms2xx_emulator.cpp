// Emulated SICK LMS2xx on a pseudo-terminal.
#include <errno.h>
#include <stdio.h>
#include <termios.h>
#include <unistd.h>

#include <cstring>
#include <string>

#include "emulators/sick_emulators.hpp"
#include "platform/pty.hpp"
#include "sick_emulator_io.hpp"
#include "sick_lidar/lms2xx.hpp"

namespace poleslam::emulators {

namespace sick = drivers::sick;

struct Lms2xxEmulator::Impl {
  platform::PtyPair pty;
  sick::Lms2xxFramer framer{false};
  hal::ScanFrame frame;
  uint8_t data[2048];
  uint8_t tx[4096];
  detail::Rng rng;
  bool streaming = false;
  uint64_t next_scan_us = 0;
  uint64_t silent_until_us = 0;
};

namespace {
hal::Status relink(const std::string& target, const std::string& link) {
  const std::string tmp = link + ".tmp";
  (void)::unlink(tmp.c_str());  // a stale temporary from a crashed run; absence is fine
  if (::symlink(target.c_str(), tmp.c_str()) != 0) return hal::Status::kIoError;
  if (::rename(tmp.c_str(), link.c_str()) != 0) return hal::Status::kIoError;
  return hal::Status::kOk;
}

uint32_t termios_baud(int fd) {
  termios t{};
  if (::tcgetattr(fd, &t) != 0) return 0;
  switch (::cfgetospeed(&t)) {
    case B9600:
      return 9600;
    case B19200:
      return 19200;
    case B38400:
      return 38400;
#ifdef B500000
    case B500000:
      return 500000;
#endif
    default:
      return 0;
  }
}
}  // namespace

Lms2xxEmulator::Lms2xxEmulator(ScanSource& source, Options opt)
    : SickEmulatorBase(source), opt_(std::move(opt)) {}

Lms2xxEmulator::~Lms2xxEmulator() {
  stop();
}

hal::Status Lms2xxEmulator::start() {
  if (running_.load()) return hal::Status::kNotReady;
  if (opt_.link_path.empty()) return hal::Status::kInvalidArgument;
  impl_ = new Impl();
  hal::Status s = platform::open_pty(&impl_->pty);
  if (s == hal::Status::kOk) s = relink(impl_->pty.slave_path, opt_.link_path);
  if (s != hal::Status::kOk) {
    delete impl_;
    impl_ = nullptr;
    return s;
  }
  stats.connections++;
  start_thread([this] { run(); });
  return hal::Status::kOk;
}

void Lms2xxEmulator::stop() {
  if (!stop_thread()) return;
  delete impl_;
  impl_ = nullptr;
  (void)::unlink(opt_.link_path.c_str());
}

void Lms2xxEmulator::run() {
  Impl& m = *impl_;
  uint8_t rx[1024];
  auto line_ok = [&]() {
    return !opt_.check_line_speed || termios_baud(m.pty.slave_hold.get()) == stats.baud.load();
  };
  auto reply = [&](bool ack, uint8_t cmd, const uint8_t* d, size_t n) {
    size_t k = 0;
    m.tx[k++] = ack ? sick::kLmsAck : sick::kLmsNak;
    if (ack) k += sick::encode_lms2xx_reply(0x80, cmd, d, n, 0x00, m.tx + k, sizeof(m.tx) - k);
    (void)detail::write_all(m.pty.master.get(), m.tx, k, 200);
  };
  while (running_.load()) {
    if (faults.disconnect.exchange(false)) {
      platform::PtyPair fresh;
      if (platform::open_pty(&fresh) == hal::Status::kOk &&
          relink(fresh.slave_path, opt_.link_path) == hal::Status::kOk) {
        m.pty = std::move(fresh);  // old master closed: the driver's slave fd hangs up
        m.framer.reset();
        stats.disconnects++;
        stats.connections++;
      }
    }
    const uint64_t now = platform::monotonic_us();
    uint64_t wait = 5000;
    if (m.streaming && m.next_scan_us > now && m.next_scan_us - now < wait)
      wait = m.next_scan_us - now;
    if (m.streaming && m.next_scan_us <= now) wait = 0;
    if (platform::poll_readable(m.pty.master.get(), static_cast<uint32_t>(wait)) > 0) {
      const ssize_t n = ::read(m.pty.master.get(), rx, sizeof(rx));
      if (n > 0 && !line_ok()) {
        stats.baud_mismatch_bytes += static_cast<uint64_t>(n);
      } else if (n > 0) {
        const uint8_t* p = rx;
        size_t len = static_cast<size_t>(n);
        for (;;) {
          const sick::FrameEvent ev = m.framer.feed(&p, &len);
          if (ev == sick::FrameEvent::kNeedMore) break;
          if (ev == sick::FrameEvent::kRejected) {
            stats.bad_commands++;
            reply(false, 0, nullptr, 0);
            continue;
          }
          if (ev != sick::FrameEvent::kTelegram) continue;
          sick::Lms2xxTelegram t;
          if (sick::parse_lms2xx(m.framer.telegram(), false, &t) != hal::Status::kOk) continue;
          const uint8_t ok = 0x00;
          if (t.command == sick::kLmsCmdStatusRequest) {
            stats.commands++;
            uint8_t st[29] = {};
            std::memcpy(st, "V02.10 ", 7);
            st[7] = m.streaming ? sick::kLmsModeContinuousAll : sick::kLmsModeOnRequest;
            reply(true, sick::kLmsReplyStatus, st, sizeof(st));
          } else if (t.command == sick::kLmsCmdModeSelect && t.data_len >= 1) {
            const uint8_t mode = t.data[0];
            uint32_t new_baud = 0;
            switch (mode) {
              case sick::kLmsModeBaud9600:
                new_baud = 9600;
                break;
              case sick::kLmsModeBaud19200:
                new_baud = 19200;
                break;
              case sick::kLmsModeBaud38400:
                new_baud = 38400;
                break;
              case sick::kLmsModeBaud500000:
                new_baud = 500000;
                break;
              default:
                break;
            }
            if (mode == sick::kLmsModeContinuousAll || mode == sick::kLmsModeOnRequest ||
                new_baud != 0) {
              stats.commands++;
              reply(true, sick::kLmsReplyModeSelect, &ok, 1);  // at the old speed
              if (new_baud != 0) stats.baud = new_baud;
              if (mode == sick::kLmsModeContinuousAll) {
                m.streaming = true;
                m.next_scan_us = platform::monotonic_us() + opt_.scan_period_us;
              }
              if (mode == sick::kLmsModeOnRequest) m.streaming = false;
            } else {
              stats.bad_commands++;
              reply(false, 0, nullptr, 0);  // modes this emulator does not model
            }
          } else if (t.command == sick::kLmsCmdRequestValues && t.data_len >= 1 &&
                     source_.next_scan(&m.frame)) {
            stats.commands++;
            const size_t dn = encode_lms2xx_scan_data(m.frame, m.data, sizeof(m.data));
            reply(true, sick::kLmsReplyValues, m.data, dn);
          } else {
            stats.bad_commands++;
            reply(false, 0, nullptr, 0);
          }
        }
      }
    }
    const uint64_t t_now = platform::monotonic_us();
    if (!m.streaming || t_now < m.next_scan_us) continue;
    m.next_scan_us += opt_.scan_period_us;
    if (m.next_scan_us < t_now) m.next_scan_us = t_now + opt_.scan_period_us;
    const uint32_t silence = faults.silence_ms.exchange(0);
    if (silence > 0) m.silent_until_us = t_now + static_cast<uint64_t>(silence) * 1000u;
    if (t_now < m.silent_until_us || !line_ok()) continue;
    if (!source_.next_scan(&m.frame)) continue;
    const size_t dn = encode_lms2xx_scan_data(m.frame, m.data, sizeof(m.data));
    const size_t tn = sick::encode_lms2xx_reply(0x80, sick::kLmsReplyValues, m.data, dn, 0x00, m.tx,
                                                sizeof(m.tx));
    if (tn == 0) continue;
    if (detail::send_telegram(m.pty.master.get(), m.tx, tn, true, tn - 1, false, faults, m.rng))
      stats.scans_sent++;
  }
}

}  // namespace poleslam::emulators
