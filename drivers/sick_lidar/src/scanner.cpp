#include "sick_lidar/scanner.hpp"

#include <cstring>

namespace poleslam::drivers::sick {

using hal::Status;

// ---------------------------------------------------------------------------------------------
// SickScannerBase

hal::ScannerStats SickScannerBase::stats() const {
  return stats_.base;
}

uint32_t SickScannerBase::retry_in_us() const {
  if (state_ != State::kDown) return 0;
  const uint64_t now = clock_.now_us();
  if (retry_at_us_ <= now) return 0;
  const uint64_t d = retry_at_us_ - now;
  return d > 0xFFFFFFFFu ? 0xFFFFFFFFu : static_cast<uint32_t>(d);
}

void SickScannerBase::go_down(uint64_t now) {
  state_ = State::kDown;
  retry_at_us_ = now + backoff_us_;
  const uint64_t next = static_cast<uint64_t>(backoff_us_) * 2;
  backoff_us_ =
      next > timing_.backoff_max_us ? timing_.backoff_max_us : static_cast<uint32_t>(next);
  rx_pos_ = rx_len_ = 0;
}

bool SickScannerBase::try_reconnect(uint64_t now) {
  if (now < retry_at_us_) return false;
  const Status s = stream_.reconnect();
  if (s == Status::kOk || s == Status::kUnsupported) {
    ++stats_.base.reconnects;
    state_ = State::kHandshake;
    return true;
  }
  ++stats_.reconnect_failures;
  go_down(clock_.now_us());
  return false;
}

bool SickScannerBase::fill_rx(uint64_t now, uint64_t until) {
  if (rx_pos_ < rx_len_) return true;
  const uint64_t wait = until > now ? until - now : 0;
  const int32_t n = stream_.read(rx_, sizeof(rx_),
                                 wait > 0xFFFFFFFFu ? 0xFFFFFFFFu : static_cast<uint32_t>(wait));
  if (n < 0) {
    const Status s = hal::read_error(n);
    if (s == Status::kTimeout || s == Status::kWouldBlock) return true;
    ++stats_.disconnects;
    go_down(clock_.now_us());
    return false;
  }
  rx_pos_ = 0;
  rx_len_ = static_cast<size_t>(n);
  rx_stamp_us_ = clock_.now_us();
  return true;
}

bool SickScannerBase::send(const uint8_t* p, size_t n, uint64_t now) {
  if (n == 0) return false;  // encoder refused: a programming error, treat as failure
  const Status s = stream_.write(p, n, timing_.reply_timeout_us);
  if (s != Status::kOk) {
    ++stats_.disconnects;
    go_down(now);
    return false;
  }
  return true;
}

uint64_t SickScannerBase::watchdog_due_us() const {
  const uint64_t silent = last_telegram_us_ + timing_.watchdog_us;
  const uint64_t noisy =
      last_scan_us_ + (timing_.noisy_watchdog_us > timing_.watchdog_us ? timing_.noisy_watchdog_us
                                                                       : timing_.watchdog_us);
  return silent < noisy ? silent : noisy;
}

void SickScannerBase::note_telegrams(uint64_t now) {
  const FramerStats& fs = framer_stats();
  const uint64_t framed = fs.telegrams + fs.rejected + stats_.decode_errors;
  if (framed != telegrams_framed_) {
    telegrams_framed_ = framed;
    last_telegram_us_ = now;
  }
}

void SickScannerBase::finish_scan(hal::ScanFrame* out, uint64_t now, bool has_device_counters) {
  out->host_stamp_us = rx_stamp_us_ != 0 ? rx_stamp_us_ : now;
  if (has_device_counters) {
    out->device_stamp_us = clock_unwrap_.unwrap(out->device_time_raw_us);
    out->dropped_before = gaps_.update(out->scan_counter);
    stats_.base.scans_dropped = gaps_.dropped();
    stats_.device_clock_wraps = clock_unwrap_.wraps();
    stats_.device_resets = clock_unwrap_.reset_count() + gaps_.reset_count();
  } else {
    out->device_stamp_us = 0;
    out->device_time_raw_us = 0;
    out->telegram_counter = 0;
    out->scan_counter = ++host_sequence_;
    out->dropped_before = 0;
  }
  ++stats_.base.scans_ok;
  last_scan_us_ = now;
  last_telegram_us_ = now;
  backoff_us_ = timing_.backoff_initial_us;
}

bool SickScannerBase::reply_overdue(uint64_t now) {
  if (now < step_deadline_us_) return false;
  ++stats_.reply_timeouts;
  return true;
}

bool SickScannerBase::reply_pending(uint64_t now) {
  if (!reply_overdue(now)) return true;
  go_down(now);
  return false;
}

void SickScannerBase::on_start_reply(bool accepted, uint64_t now) {
  if (accepted) {
    state_ = State::kStreaming;
    started_ = true;
    last_scan_us_ = now;  // the watchdog waits for the first scan from here
    last_telegram_us_ = now;
  } else {
    ++stats_.naks;
    go_down(now);
  }
}

bool SickScannerBase::set_line_baud(uint32_t baud, uint64_t now) {
  const Status s = stream_.set_baud_rate(baud);
  if (s == Status::kOk || s == Status::kUnsupported) return true;
  ++stats_.disconnects;
  go_down(now);
  return false;
}

Status SickScannerBase::send_stop(const uint8_t* cmd, size_t n) {
  if (!started_ || state_ == State::kDown) return Status::kNotReady;
  started_ = false;
  return stream_.write(cmd, n, timing_.reply_timeout_us);
}

Status SickScannerBase::poll(hal::ScanFrame* out, uint32_t timeout_us) {
  if (out == nullptr) return Status::kInvalidArgument;
  const uint64_t deadline = clock_.now_us() + timeout_us;
  Status result = Status::kTimeout;
  for (;;) {
    uint64_t now = clock_.now_us();
    if (state_ == State::kDown) {
      if (!try_reconnect(now)) {
        result = Status::kDisconnected;
        break;
      }
      begin_handshake();
    }
    if (state_ == State::kHandshake && !advance_handshake(now)) {
      result = Status::kDisconnected;
      break;
    }
    const Drain drained = drain_rx(out, now);
    note_telegrams(now);
    if (drained == Drain::kScan) {
      // Checked before kDown: a CoLa request-mode send failure after the scan still delivers
      // the scan.
      result = Status::kOk;
      break;
    }
    if (state_ == State::kDown) {
      result = Status::kDisconnected;
      break;
    }
    if (drained == Drain::kProgress) continue;  // send the next command
    now = clock_.now_us();
    if (state_ == State::kStreaming && now > watchdog_due_us()) {
      ++stats_.base.watchdog_trips;
      if (last_telegram_us_ > last_scan_us_) ++stats_.noisy_watchdog_trips;
      go_down(now);
      result = Status::kStale;
      break;
    }
    if (now >= deadline) break;
    uint64_t until = deadline;
    if (state_ == State::kHandshake && step_deadline_us_ < until) until = step_deadline_us_;
    if (state_ == State::kStreaming && watchdog_due_us() + 1 < until) until = watchdog_due_us() + 1;
    if (!fill_rx(now, until)) {
      result = Status::kDisconnected;
      break;
    }
  }
  const FramerStats& fs = framer_stats();
  stats_.base.telegrams_rejected = fs.rejected + stats_.decode_errors;
  stats_.base.bytes_discarded = fs.bytes_discarded;
  return result;
}

// ---------------------------------------------------------------------------------------------
// Lms2xxScanner

Lms2xxScanner::Lms2xxScanner(hal::ByteStream& stream, const hal::Clock& clock,
                             const Lms2xxScannerConfig& cfg)
    : SickScannerBase(stream, clock, cfg.timing), cfg_(cfg), framer_(true) {
  begin_handshake();
}

void Lms2xxScanner::begin_handshake() {
  framer_.reset();
  rx_pos_ = rx_len_ = 0;
  step_ = Step::kProbe;
  probe_count_ = 0;
  probe_idx_ = 0;
  const uint32_t candidates[3] = {stats_.line_baud, cfg_.initial_baud, cfg_.target_baud};
  for (uint32_t b : candidates) {
    if (b == 0) continue;
    bool dup = false;
    for (int i = 0; i < probe_count_; ++i) dup = dup || probe_bauds_[i] == b;
    if (!dup) probe_bauds_[probe_count_++] = b;
  }
}

bool Lms2xxScanner::advance_handshake(uint64_t now) {
  uint8_t cmd[16];
  switch (step_) {
    case Step::kProbe: {
      if (probe_count_ > 0) {
        if (!set_line_baud(probe_bauds_[probe_idx_], now)) return false;
      }
      framer_.reset();
      rx_pos_ = rx_len_ = 0;
      if (!send(cmd, encode_lms2xx_status_request(cmd, sizeof(cmd)), now)) return false;
      step_ = Step::kAwaitProbe;
      await_reply(now);
      return true;
    }
    case Step::kSetBaud: {
      uint8_t mode = 0;
      if (lms2xx_baud_mode(cfg_.target_baud, &mode) != Status::kOk) {
        step_ = Step::kStart;  // unsupported speed in config: keep the current one
        return advance_handshake(now);
      }
      if (!send(cmd, encode_lms2xx_mode(mode, cmd, sizeof(cmd)), now)) return false;
      step_ = Step::kAwaitBaud;
      await_reply(now);
      return true;
    }
    case Step::kStart: {
      if (!send(cmd, encode_lms2xx_mode(kLmsModeContinuousAll, cmd, sizeof(cmd)), now))
        return false;
      step_ = Step::kAwaitStart;
      await_reply(now);
      return true;
    }
    case Step::kAwaitProbe:
      if (!reply_overdue(now)) return true;
      if (++probe_idx_ < probe_count_) {
        step_ = Step::kProbe;
        return advance_handshake(now);
      }
      go_down(now);
      return false;
    case Step::kAwaitBaud:
    case Step::kAwaitStart:
      return reply_pending(now);
  }
  return true;
}

void Lms2xxScanner::on_ack_nak(bool ack) {
  if (ack) return;
  ++stats_.naks;
  if (state_ == State::kHandshake) go_down(clock_.now_us());
}

bool Lms2xxScanner::on_telegram(hal::ScanFrame* out, uint64_t now) {
  Lms2xxTelegram t;
  if (parse_lms2xx(framer_.telegram(), true, &t) != Status::kOk) {
    ++stats_.decode_errors;
    return false;
  }
  if (state_ == State::kHandshake) {
    switch (step_) {
      case Step::kAwaitProbe:
        stats_.line_baud = probe_count_ > 0 ? probe_bauds_[probe_idx_] : 0;
        step_ = (cfg_.target_baud != 0 && cfg_.target_baud != stats_.line_baud) ? Step::kSetBaud
                                                                                : Step::kStart;
        return false;
      case Step::kAwaitBaud:
        if (t.command != kLmsReplyModeSelect) return false;
        if (t.data_len >= 1 && t.data[0] == 0x00) {
          // The LMS replied at the old speed; only now does the host follow.
          if (!set_line_baud(cfg_.target_baud, now)) return false;
          framer_.reset();
          rx_pos_ = rx_len_ = 0;
          stats_.line_baud = cfg_.target_baud;
          ++stats_.baud_changes;
        } else {
          ++stats_.naks;
        }
        step_ = Step::kStart;
        return false;
      case Step::kAwaitStart:
        if (t.command == kLmsReplyModeSelect) {
          on_start_reply(t.data_len >= 1 && t.data[0] == 0x00, now);
          return false;
        }
        if (t.command != kLmsReplyValues) return false;
        state_ = State::kStreaming;  // already streaming: the scan proves it
        started_ = true;
        break;
      default:
        return false;
    }
  }
  if (state_ != State::kStreaming || t.command != kLmsReplyValues) return false;
  if (decode_lms2xx_scan(t.data, t.data_len, cfg_.decode, out) != Status::kOk) {
    ++stats_.decode_errors;
    return false;
  }
  out->scan_frequency_hz = 0.0f;
  finish_scan(out, now, false);
  return true;
}

SickScannerBase::Drain Lms2xxScanner::drain_rx(hal::ScanFrame* out, uint64_t now) {
  const State before = state_;
  const Step step_before = step_;
  for (;;) {
    const FrameEvent ev = feed_rx(framer_);
    if (ev == FrameEvent::kNeedMore) return Drain::kNeedMore;
    if (ev == FrameEvent::kTelegram && on_telegram(out, now)) return Drain::kScan;
    if (ev == FrameEvent::kAck || ev == FrameEvent::kNak) on_ack_nak(ev == FrameEvent::kAck);
    if (state_ != before || step_ != step_before) return Drain::kProgress;
  }
}

Status Lms2xxScanner::stop() {
  uint8_t cmd[16];
  return send_stop(cmd, encode_lms2xx_mode(kLmsModeOnRequest, cmd, sizeof(cmd)));
}

// ---------------------------------------------------------------------------------------------
// ColaScanner

ColaScanner::ColaScanner(hal::ByteStream& stream, const hal::Clock& clock,
                         const ColaScannerConfig& cfg)
    : SickScannerBase(stream, clock, cfg.timing), cfg_(cfg) {
  begin_handshake();
}

const FramerStats& ColaScanner::framer_stats() const {
  return cfg_.variant == ColaVariant::kB ? framer_b_.stats() : framer_a_.stats();
}

void ColaScanner::begin_handshake() {
  framer_a_.reset();
  framer_b_.reset();
  rx_pos_ = rx_len_ = 0;
  step_ = cfg_.login ? Step::kLogin : Step::kStart;
}

bool ColaScanner::advance_handshake(uint64_t now) {
  uint8_t cmd[64];
  switch (step_) {
    case Step::kLogin:
      if (!send(cmd,
                encode_cola_login(cfg_.variant, cfg_.access_level, cfg_.password_hash, cmd,
                                  sizeof(cmd)),
                now))
        return false;
      step_ = Step::kAwaitLogin;
      await_reply(now);
      return true;
    case Step::kStart: {
      const size_t n = cfg_.request_mode
                           ? encode_cola_request_scan(cfg_.variant, cmd, sizeof(cmd))
                           : encode_cola_scan_stream(cfg_.variant, true, cmd, sizeof(cmd));
      if (!send(cmd, n, now)) return false;
      step_ = Step::kAwaitStart;
      await_reply(now);
      return true;
    }
    case Step::kAwaitLogin:
    case Step::kAwaitStart:
      return reply_pending(now);
  }
  return true;
}

bool ColaScanner::on_telegram(const uint8_t* p, size_t n, hal::ScanFrame* out, uint64_t now) {
  ColaMessage m;
  if (parse_cola_message(p, n, &m) != Status::kOk) {
    ++stats_.decode_errors;
    return false;
  }
  if (std::strcmp(m.type, "sFA") == 0) {
    ++stats_.naks;
    if (state_ == State::kHandshake) go_down(now);
    return false;
  }
  const bool is_scan = std::strcmp(m.name, "LMDscandata") == 0 &&
                       (std::strcmp(m.type, "sSN") == 0 || std::strcmp(m.type, "sRA") == 0);
  if (state_ == State::kHandshake) {
    uint32_t v = 0;
    if (step_ == Step::kAwaitLogin && std::strcmp(m.type, "sAN") == 0 &&
        std::strcmp(m.name, "SetAccessMode") == 0) {
      if (cola_first_param(cfg_.variant, m, &v) == Status::kOk && v == 1) {
        step_ = Step::kStart;
      } else {
        ++stats_.naks;
        go_down(now);
      }
      return false;
    }
    if (step_ == Step::kAwaitStart && !cfg_.request_mode && std::strcmp(m.type, "sEA") == 0 &&
        std::strcmp(m.name, "LMDscandata") == 0) {
      on_start_reply(cola_first_param(cfg_.variant, m, &v) == Status::kOk && v == 1, now);
      return false;
    }
    if (step_ != Step::kAwaitStart || !is_scan) return false;
    state_ = State::kStreaming;
    started_ = !cfg_.request_mode;
  }
  if (!is_scan) return false;
  if (decode_lmdscandata(cfg_.variant, p, n, cfg_.decode, &meta_, out) != Status::kOk) {
    ++stats_.decode_errors;
    return false;
  }
  finish_scan(out, now, true);
  if (cfg_.request_mode) {
    uint8_t cmd[32];
    (void)send(cmd, encode_cola_request_scan(cfg_.variant, cmd, sizeof(cmd)), now);
  }
  return true;
}

SickScannerBase::Drain ColaScanner::drain_rx(hal::ScanFrame* out, uint64_t now) {
  const State before = state_;
  const Step step_before = step_;
  for (;;) {
    FrameEvent ev;
    TelegramView tv;
    if (cfg_.variant == ColaVariant::kB) {
      ev = feed_rx(framer_b_);
      tv = framer_b_.telegram();
    } else {
      ev = feed_rx(framer_a_);
      tv = framer_a_.telegram();
    }
    if (ev == FrameEvent::kNeedMore) return Drain::kNeedMore;
    if (ev == FrameEvent::kTelegram && on_telegram(tv.data, tv.size, out, now)) return Drain::kScan;
    if (state_ != before || step_ != step_before) return Drain::kProgress;
  }
}

Status ColaScanner::stop() {
  uint8_t cmd[32];
  return send_stop(cmd, encode_cola_scan_stream(cfg_.variant, false, cmd, sizeof(cmd)));
}

}  // namespace poleslam::drivers::sick
