// can_encoder/encoder_decoder.hpp: pure decoder for a pair of CANopen drives reporting their
// wheel encoder position in TPDOs, optionally latched by SYNC, supervised by heartbeat.
//
// Frame layout (CAN 2.0A, 11-bit identifiers; CiA 301 pre-defined connection set):
//
//   COB-ID              DLC   byte:  0    1    2    3    4    5    6    7
//   0x080 SYNC          0|1          [counter 1..overflow]  (counter only if sync_has_counter)
//   0x180+node TPDO1    >=n          position counts: 4/3/2 bytes little endian at
//                                    WheelConfig::position_offset; optional 8-bit sequence
//                                    byte at WheelConfig::sequence_byte; other bytes ignored
//   0x700+node heartbeat 1           NMT state: 0x00 boot-up, 0x04 stopped, 0x05 operational,
//                                    0x7F pre-operational (bit 7, the node-guarding toggle bit,
//                                    is ignored)
//
// Every frame goes through on_frame(); time is taken from CanFrame::stamp_us only (host
// monotonic), so the decoder is deterministic and replays a log exactly as it ran live.
// check() advances time without a frame (receive timeouts) to detect silent wheels.
//
// Guarantee: an increment is emitted only when both wheels delivered a trustworthy new sample
// for the same instant (same SYNC epoch, or within pair_window_us in free-running mode). A
// rejected or missing sample never becomes a rotation: positions are absolute, so the next good
// pair measures the full rotation since the previous good pair (dt_s spans the gap). After a
// discontinuity that cannot be bridged (stale wheel, boot-up, counter reset), the next good pair
// re-anchors and no increment is emitted for the gap (counted as a resync).
//
// Not thread-safe: one thread owns a decoder. No allocation, no system calls.
#pragma once

#include <cstdint>

#include "canopen/canopen.hpp"
#include "hal/can_bus.hpp"
#include "hal/status.hpp"
#include "hal/wheel_encoder.hpp"

namespace poleslam::drivers::can_encoder {

using canopen::kCobHeartbeat;
using canopen::kCobSync;
using canopen::kCobTpdo1;
using canopen::NmtState;

enum class Side : uint8_t { kLeft = 0, kRight = 1 };

struct WheelConfig {
  uint8_t node_id = 1;             ///< CANopen node id 1..127
  uint32_t tpdo_cob_id = 0;        ///< 0: 0x180 + node_id (TPDO1); otherwise this 11-bit id
  uint8_t position_offset = 0;     ///< first data byte of the position counts
  uint8_t position_bits = 32;      ///< 16, 24 or 32: the counter wraps at 2^bits
  int8_t direction = +1;           ///< +1: counts increase when this wheel drives the robot forward
  double counts_per_rev = 4096.0;  ///< encoder counts per motor revolution (after quadrature)
  double gear_ratio = 1.0;         ///< motor revolutions per wheel revolution
  /// Data byte holding an 8-bit counter the drive increments with every TPDO it sends (e.g. a
  /// mapped manufacturer object); -1 when the TPDO carries none. With it, duplicates, lost
  /// frames and reordered frames are detected exactly; without it only by SYNC epoch and time.
  int8_t sequence_byte = -1;
};

enum class Pairing : uint8_t {
  /// Drives latch their position on SYNC (TPDO transmission type 1..240): the left and right
  /// samples after SYNC n form one pair, and dt is measured between SYNC frames.
  kSync,
  /// Drives send TPDOs on their event timer: samples closer than pair_window_us form a pair.
  kFreeRunning,
};

struct Config {
  WheelConfig left;
  WheelConfig right{2};
  Pairing pairing = Pairing::kSync;
  uint32_t sync_cob_id = kCobSync;
  /// SYNC frames carry the CiA 301 counter (DLC 1, values 1..sync_counter_overflow). Lets the
  /// decoder count SYNCs it missed and reject duplicated / reordered SYNCs.
  bool sync_has_counter = true;
  uint8_t sync_counter_overflow = 240;  ///< object 0x1019, 2..240
  uint16_t sequence_modulo = 256;       ///< TPDO sequence byte wraps at this value (4..256)
  /// Nominal TPDO (free-running) or SYNC period. Free-running without a sequence byte: a
  /// TPDO earlier than half this after the previous one is a duplicate; a gap above 1.5 periods
  /// counts the missing frames. 0 disables those time checks.
  uint32_t expected_period_us = 20000;
  uint32_t pair_window_us = 5000;       ///< free-running: max |t_left - t_right| of one pair
  double max_wheel_speed_radps = 20.0;  ///< at the wheel; a faster apparent rotation is a jump
  double jump_slack_rad = 0.02;         ///< added to max speed * dt (stamp jitter, quantisation)
  /// A wheel whose samples are rejected this many times in a row (jumps or sequence mismatch)
  /// with mutually consistent values is re-anchored there (counter reset, drive re-homed).
  uint32_t resync_after = 3;
  uint32_t stale_timeout_us = 100000;  ///< no TPDO for this long: wheel stale
  uint32_t heartbeat_timeout_us = 0;   ///< 0: heartbeat not supervised; else consumer time
};

/// What the last on_frame()/check() call detected (the first fault when there were several).
enum class Fault : uint8_t {
  kNone,
  kIgnored,     ///< not a frame of this decoder (other id, extended, RTR)
  kMalformed,   ///< DLC too short, bad SYNC counter or NMT byte
  kDuplicate,   ///< same frame delivered twice
  kMissing,     ///< one or more TPDOs / SYNCs never arrived (sample still used if good)
  kOutOfOrder,  ///< a frame older than one already used, or ahead of its SYNC
  kJump,        ///< rotation faster than max_wheel_speed_radps
  kWrap,        ///< informational: the counter wrapped (increment is still correct)
  kStale,       ///< a wheel has been silent longer than stale_timeout_us
  kDeadDrive,   ///< heartbeat timeout or drive not operational
  kBootUp,      ///< drive announced a (re)boot: its counter may have restarted
  kResync,      ///< re-anchored; no increment for the discontinuity
  kBusError,    ///< an error frame passed by (counted, otherwise ignored)
  kNoSync,      ///< SYNC pairing: TPDO before the first SYNC
};
const char* to_string(Fault f);

struct WheelStats {
  uint64_t tpdo_frames = 0;   ///< TPDOs with this wheel's COB-ID (any content)
  uint64_t samples_used = 0;  ///< samples that passed every check
  uint64_t duplicates = 0;
  uint64_t missing = 0;  ///< expected TPDOs that never arrived in time
  uint64_t out_of_order = 0;
  uint64_t jumps = 0;
  uint64_t wraps = 0;
  uint64_t malformed = 0;
  uint64_t stale_events = 0;  ///< transitions into stale
  uint64_t dead_events = 0;   ///< transitions into heartbeat-dead / not operational
  uint64_t boot_ups = 0;
  uint64_t heartbeats = 0;
  uint64_t untrusted = 0;  ///< TPDOs dropped because the drive is not operational / dead
};

struct EncoderStats {
  WheelStats wheel[2];  ///< indexed by Side
  uint64_t increments = 0;
  uint64_t anchors = 0;  ///< pairs used as a new reference (first one + resyncs)
  uint64_t resyncs = 0;  ///< anchors after a discontinuity (rotation of the gap lost)
  uint64_t sync_frames = 0;
  uint64_t sync_missed = 0;  ///< gaps in the SYNC counter
  uint64_t sync_duplicates = 0;
  uint64_t sync_out_of_order = 0;
  uint64_t sync_malformed = 0;
  uint64_t incomplete_epochs = 0;   ///< SYNC epochs that ended without a pair
  uint64_t unpaired = 0;            ///< free-running samples that found no partner in time
  uint64_t stamp_not_advanced = 0;  ///< pairs stamped no later than the last increment (dropped)
  uint64_t no_sync = 0;             ///< TPDOs before the first SYNC (SYNC pairing)
  uint64_t ignored = 0;             ///< frames not addressed to this decoder
  uint64_t bus_errors = 0;          ///< error frames
};

struct WheelHealth {
  bool seen = false;  ///< at least one TPDO used
  bool stale = false;
  bool dead = false;  ///< heartbeat supervision failed or state not operational
  NmtState nmt = NmtState::kUnknown;
  uint64_t last_sample_us = 0;
};

class EncoderDecoder {
 public:
  /// The config is copied. Call validate() first: an invalid config makes every call return
  /// kInvalidArgument.
  explicit EncoderDecoder(const Config& config);

  /// @return kOk or kInvalidArgument with *why (may be null) naming the field.
  static hal::Status validate(const Config& config, const char** why);

  /// Feeds one received frame.
  /// @return kOk: a new increment is in *out (out may not be null).
  ///         kWouldBlock: frame consumed, no increment yet (includes detected and recovered
  ///                      faults: see last_fault() and stats()).
  ///         kMalformed: a frame with our id but an impossible layout (counted).
  ///         kStale: a wheel is stale or its drive dead; no increment until it recovers.
  ///         kInvalidArgument: invalid config or null out.
  hal::Status on_frame(const hal::CanFrame& frame, hal::WheelIncrement* out);

  /// Advances time to now_us without a frame. @return kStale while a wheel is stale or dead,
  /// else kOk.
  hal::Status check(uint64_t now_us);

  /// Forget all samples and anchors (e.g. after the transport reconnected). Stats are kept.
  void reset();

  Fault last_fault() const { return last_fault_; }
  const EncoderStats& stats() const { return stats_; }
  WheelHealth health(Side side) const;
  bool healthy() const;  ///< both wheels seen, neither stale nor dead
  const Config& config() const { return config_; }

  /// Rotation in rad at the wheel for a signed count difference (sign and gear applied).
  double counts_to_rad(Side side, int64_t delta_counts) const;

 private:
  struct Sample {
    bool valid = false;
    uint32_t raw = 0;
    uint64_t stamp_us = 0;  ///< sample time used for dt (SYNC stamp in SYNC mode)
    uint64_t rx_us = 0;     ///< frame receive stamp
  };
  struct Wheel {
    uint32_t cob_id = 0;
    uint32_t mask = 0;
    uint8_t min_dlc = 0;
    double rad_per_count = 0.0;
    Sample ref;                ///< last accepted sample (jump reference)
    Sample epoch;              ///< SYNC mode: sample of the current epoch; free: pending sample
    uint8_t epoch_frames = 0;  ///< TPDOs seen in the current epoch (SYNC mode)
    uint8_t epoch_data[8] = {};
    bool epoch_poisoned = false;
    bool have_seq = false;
    uint8_t last_seq = 0;
    uint64_t last_seq_epoch = 0;
    uint32_t jump_run = 0;  ///< consecutive mutually consistent jump rejections
    Sample jump_last;       ///< last rejected sample of that run
    uint32_t seq_run = 0;   ///< consecutive sequence/epoch mismatches with one offset
    uint8_t seq_run_offset = 0;
    bool have_last_tpdo = false;
    uint64_t last_tpdo_us = 0;  ///< receive stamp of the previous well-formed TPDO
    bool stale = false;
    bool dead = false;
    bool seen = false;
    uint64_t last_rx_us = 0;
    uint64_t last_heartbeat_us = 0;
    bool heartbeat_seen = false;
    NmtState nmt = NmtState::kUnknown;
  };

  hal::Status handle_sync(const hal::CanFrame& f);
  hal::Status handle_tpdo(int side, const hal::CanFrame& f, hal::WheelIncrement* out);
  hal::Status handle_heartbeat(int side, const hal::CanFrame& f);
  /// Checks a sample against the wheel reference; updates the reference when accepted.
  bool accept_sample(int side, uint32_t raw, uint64_t stamp_us, uint64_t rx_us);
  hal::Status try_pair(hal::WheelIncrement* out);
  void close_epoch();
  void update_liveness(uint64_t now_us);
  void note(Fault f);
  /// Counts a TPDO whose sequence byte repeats (duplicate) or went back (out of order), by
  /// seq_d = (seq - last) mod `modulo`. @return true when the TPDO is to be dropped.
  bool reject_sequence(WheelStats& ws, unsigned seq_d, unsigned modulo);
  int64_t delta_counts(int side, uint32_t from, uint32_t to) const;
  uint32_t read_position(int side, const hal::CanFrame& f) const;
  bool any_unhealthy() const;
  void invalidate_wheel(int side);

  Config config_;
  bool config_ok_ = false;
  Wheel wheel_[2];
  EncoderStats stats_;
  Fault last_fault_ = Fault::kNone;
  // SYNC state
  bool have_sync_ = false;
  uint8_t sync_counter_ = 0;
  uint64_t epoch_ = 0;
  uint64_t epoch_stamp_us_ = 0;
  bool epoch_emitted_ = false;
  // Counters of SYNCs refused for their stamp since the last accepted one (counted as out of
  // order; not again as missed when the next SYNC shows their counter gap). 0: an empty entry.
  uint8_t stamp_refused_[4] = {0, 0, 0, 0};
  // Pair anchor (positions of the previous emitted pair)
  bool anchored_ = false;
  bool need_anchor_ = true;
  uint32_t anchor_raw_[2] = {0, 0};
  uint64_t anchor_stamp_us_ = 0;
  // time base
  canopen::FrameClock clock_;  ///< time base of the stamps fed
};

}  // namespace poleslam::drivers::can_encoder
