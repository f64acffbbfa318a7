// sick_lidar/scanner.hpp: device adapters implementing hal::RangeScanner over an injected
// hal::ByteStream and hal::Clock.
//
// State machine (both adapters):
//   kHandshake -> (LMS2xx: probe baud with a status request, optional baud change)
//                 (CoLa:   optional login sMN SetAccessMode)
//              -> start stream (LMS2xx: mode 0x24; CoLa: sEN LMDscandata 1, or sRN per scan)
//              -> kStreaming: every complete scan is returned by poll()
//   any read/write failure, reply timeout or watchdog trip -> kDown: wait the back-off
//   (doubling from backoff_initial_us to backoff_max_us, reset after a good scan), then
//   ByteStream::reconnect() and kHandshake again.
//
// Settings: the only commands sent are those listed in lms2xx.hpp / cola.hpp: login, scan
// stream on/off, scan request, status request and — only when the user configures
// target_baud — the LMS2xx baud change (volatile on the device: it is back to 9600 after a
// power cycle). No measuring mode, resolution or parameter is ever written.
//
// Output: poll() fills the caller's ScanFrame; its contents are unspecified unless poll()
// returned kOk (a telegram that fails to decode may have been written into it).
//
// Threading: poll(), stop() and stats() from one thread. poll() never blocks longer than
// timeout_us (plus one write of a short command). While kDown, poll() returns kDisconnected
// at once; callers wait retry_in_us() before polling again to avoid spinning.
#pragma once

#include <cstdint>

#include "hal/byte_stream.hpp"
#include "hal/clock.hpp"
#include "hal/range_scanner.hpp"
#include "sick_lidar/cola.hpp"
#include "sick_lidar/counters.hpp"
#include "sick_lidar/lms2xx.hpp"

namespace poleslam::drivers::sick {

/// The watchdog (streaming only) tells a dead device from a noisy line. A device that is
/// silent, or sends nothing that frames as a telegram, is dead for the adapter after
/// watchdog_us and is reconnected. A device whose telegrams keep arriving but fail their
/// checksum or decode (line noise, EMI) is alive: a reconnect would not clean the line and
/// would drop the good telegrams buffered or in flight, so the adapter waits for the intact
/// ones and reconnects only after noisy_watchdog_us without a scan.
struct AdapterTiming {
  uint32_t reply_timeout_us = 500000;    ///< wait for a command reply
  uint32_t watchdog_us = 500000;         ///< no scan and no telegram at all for this long -> kStale
  uint32_t noisy_watchdog_us = 5000000;  ///< no scan for this long, although rejected
                                         ///< telegrams kept coming -> kStale (>= watchdog_us)
  uint32_t backoff_initial_us = 50000;   ///< first reconnect delay
  uint32_t backoff_max_us = 2000000;
};

/// Counters beyond hal::ScannerStats (all monotonic).
struct SickDriverStats {
  hal::ScannerStats base;
  uint64_t disconnects = 0;           ///< transport reported kDisconnected / kIoError
  uint64_t reconnect_failures = 0;    ///< ByteStream::reconnect() did not succeed
  uint64_t reply_timeouts = 0;        ///< a command got no reply in time
  uint64_t naks = 0;                  ///< LMS2xx NAK / refused mode; CoLa sFA / refused login
  uint64_t decode_errors = 0;         ///< framed telegram that did not decode (also in rejected)
  uint64_t noisy_watchdog_trips = 0;  ///< of base.watchdog_trips: telegrams came, none decoded
  uint64_t device_clock_wraps = 0;    ///< 32-bit device microsecond clock wraps seen
  uint64_t device_resets = 0;         ///< counter or clock went backwards (device restarted)
  uint64_t baud_changes = 0;
  uint32_t line_baud = 0;  ///< LMS2xx: speed the device answered at (0 unknown)
};

/// Shared plumbing of both adapters (not used directly).
class SickScannerBase : public hal::RangeScanner {
 public:
  /// Reconnect, handshake, framing, watchdog and back-off as described at the top of this file;
  /// the protocol parts are the adapter's hooks below.
  hal::Status poll(hal::ScanFrame* out, uint32_t timeout_us) override;
  hal::ScannerStats stats() const override;
  const SickDriverStats& detail() const { return stats_; }
  /// Microseconds until the next reconnect attempt (0 when not waiting).
  uint32_t retry_in_us() const;
  bool streaming() const { return state_ == State::kStreaming; }
  /// Counters of the framer the adapter reads with.
  virtual const FramerStats& framer_stats() const = 0;

 protected:
  enum class State : uint8_t { kDown, kHandshake, kStreaming };
  /// What drain_rx() stopped on.
  enum class Drain : uint8_t {
    kNeedMore,  ///< rx_ is used up with nothing to act on
    kScan,      ///< *out holds a scan
    kProgress,  ///< state or handshake step changed: poll() acts on it before reading more
  };
  SickScannerBase(hal::ByteStream& stream, const hal::Clock& clock, const AdapterTiming& t)
      : stream_(stream), clock_(clock), timing_(t), backoff_us_(t.backoff_initial_us) {}

  /// Adapter hooks called by poll(). begin_handshake() resets the framer(s) and the first step
  /// after a (re)connect; advance_handshake() sends the command of the current step or times
  /// out its reply (false when it went down); drain_rx() feeds rx_ to the framer.
  virtual void begin_handshake() = 0;
  virtual bool advance_handshake(uint64_t now) = 0;
  virtual Drain drain_rx(hal::ScanFrame* out, uint64_t now) = 0;

  /// Feeds the unread part of rx_ to `framer` up to its next event.
  template <class Framer>
  FrameEvent feed_rx(Framer& framer) {
    const uint8_t* p = rx_ + rx_pos_;
    size_t len = rx_len_ - rx_pos_;
    const FrameEvent ev = framer.feed(&p, &len);
    rx_pos_ = rx_len_ - len;
    return ev;
  }
  /// Starts the reply timer of the handshake step just sent.
  void await_reply(uint64_t now) { step_deadline_us_ = now + timing_.reply_timeout_us; }
  /// @return true (and counts it) once the awaited reply is overdue.
  bool reply_overdue(uint64_t now);
  /// @return true while the awaited reply may still come; once overdue, goes down (false).
  bool reply_pending(uint64_t now);
  /// The device's answer to the start command: streaming from now on, or refused (down).
  void on_start_reply(bool accepted, uint64_t now);
  /// Sets the line speed; goes down when the transport fails. @return false when down.
  bool set_line_baud(uint32_t baud, uint64_t now);
  /// Sends a stop command if this adapter started streaming.
  hal::Status send_stop(const uint8_t* cmd, size_t n);
  /// Enters kDown; the next attempt waits the current back-off, which then doubles.
  void go_down(uint64_t now);
  /// kDown handling: reconnect when due. @return true when the stream is open again.
  bool try_reconnect(uint64_t now);
  /// Reads into rx_ if it is empty. @return false (and goes down) on transport failure.
  bool fill_rx(uint64_t now, uint64_t until);
  bool send(const uint8_t* p, size_t n, uint64_t now);
  /// When the watchdog trips (streaming): the earlier of silence (no telegram, watchdog_us)
  /// and noise (no scan, noisy_watchdog_us).
  uint64_t watchdog_due_us() const;
  /// Notes the telegrams framed since the last call (the watchdog's sign of life).
  void note_telegrams(uint64_t now);
  /// Stamps and counts a decoded scan.
  void finish_scan(hal::ScanFrame* out, uint64_t now, bool has_device_counters);

  hal::ByteStream& stream_;
  const hal::Clock& clock_;
  AdapterTiming timing_;
  State state_ = State::kHandshake;
  uint64_t retry_at_us_ = 0;
  uint32_t backoff_us_;
  uint64_t last_scan_us_ = 0;
  uint64_t last_telegram_us_ = 0;  ///< last telegram framed, good or rejected (watchdog)
  uint64_t telegrams_framed_ = 0;  ///< framer telegrams + rejected + decode errors seen so far
  uint64_t step_deadline_us_ = 0;  ///< reply timeout of the current handshake step
  uint64_t rx_stamp_us_ = 0;
  uint8_t rx_[4096];
  size_t rx_pos_ = 0, rx_len_ = 0;
  SickDriverStats stats_;
  DeviceClockUnwrapper clock_unwrap_;
  ScanGapDetector gaps_{16};
  uint32_t host_sequence_ = 0;
  bool started_ = false;  ///< this adapter started the stream (stop() undoes it)
};

struct Lms2xxScannerConfig {
  AdapterTiming timing;
  Lms2xxDecodeOptions decode;
  uint32_t initial_baud = 9600;  ///< the device's power-on speed
  uint32_t target_baud = 0;      ///< 0: never change the speed; else 9600/19200/38400/500000
};

/// LMS2xx over a serial ByteStream. Scans have no device counter or clock in the default
/// 0xB0 output, so scan_counter is the host's own sequence and dropped scans cannot be seen.
class Lms2xxScanner final : public SickScannerBase {
 public:
  Lms2xxScanner(hal::ByteStream& stream, const hal::Clock& clock, const Lms2xxScannerConfig& cfg);
  /// Returns the device to "values on request" (mode 0x25) if this adapter started streaming.
  hal::Status stop();
  const FramerStats& framer_stats() const override { return framer_.stats(); }

 private:
  enum class Step : uint8_t { kProbe, kAwaitProbe, kSetBaud, kAwaitBaud, kStart, kAwaitStart };
  void begin_handshake() override;
  /// Handles one framed telegram. @return true when *out holds a scan.
  bool on_telegram(hal::ScanFrame* out, uint64_t now);
  void on_ack_nak(bool ack);
  bool advance_handshake(uint64_t now) override;
  Drain drain_rx(hal::ScanFrame* out, uint64_t now) override;

  Lms2xxScannerConfig cfg_;
  Lms2xxFramer framer_;
  Step step_ = Step::kProbe;
  uint32_t probe_bauds_[3] = {};
  int probe_count_ = 0, probe_idx_ = 0;
};

struct ColaScannerConfig {
  ColaVariant variant = ColaVariant::kB;
  AdapterTiming timing;
  ColaDecodeOptions decode;
  bool login = false;        ///< send sMN SetAccessMode first (not needed to stream)
  uint8_t access_level = 3;  ///< 3 = authorised client
  uint32_t password_hash = 0xF4724744u;
  bool request_mode = false;  ///< false: sEN LMDscandata 1 stream; true: sRN per scan
};

/// LMS1xx / LMS5xx / TiM over TCP (CoLa A or B).
class ColaScanner final : public SickScannerBase {
 public:
  ColaScanner(hal::ByteStream& stream, const hal::Clock& clock, const ColaScannerConfig& cfg);
  /// Sends sEN LMDscandata 0 if this adapter enabled the stream.
  hal::Status stop();
  const FramerStats& framer_stats() const override;
  /// Header fields of the last decoded scan.
  const LmdScanData& last_header() const { return meta_; }

 private:
  enum class Step : uint8_t { kLogin, kAwaitLogin, kStart, kAwaitStart };
  void begin_handshake() override;
  bool on_telegram(const uint8_t* p, size_t n, hal::ScanFrame* out, uint64_t now);
  bool advance_handshake(uint64_t now) override;
  Drain drain_rx(hal::ScanFrame* out, uint64_t now) override;

  ColaScannerConfig cfg_;
  ColaAFramer framer_a_;
  ColaBFramer framer_b_;
  LmdScanData meta_;
  Step step_ = Step::kStart;
};

}  // namespace poleslam::drivers::sick
