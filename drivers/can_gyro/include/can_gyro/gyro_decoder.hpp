// can_gyro/gyro_decoder.hpp: pure decoder for a CANopen-style yaw-rate sensor (a gyro or IMU
// node) reporting its z-axis rate in a TPDO, optionally supervised by heartbeat.
//
// Frame layout (CAN 2.0A, 11-bit identifiers; CiA 301 pre-defined connection set):
//
//   COB-ID               DLC    byte:  0    1    2    3    4    5    6    7
//   cob_id (0x185)       >=n           yaw rate: 2 or 4 bytes little-endian two's complement at
//                                      Config::rate_offset; optional 8-bit sequence byte at
//                                      Config::sequence_byte; other bytes ignored
//   0x700+node heartbeat 1             NMT state: 0x00 boot-up, 0x04 stopped, 0x05 operational,
//                                      0x7F pre-operational (bit 7, the node-guarding toggle
//                                      bit, is ignored); only when Config::node_id != 0
//
// rate_radps = direction * counts * rate_lsb_radps. Every frame goes through on_frame(); time
// is taken from CanFrame::stamp_us only (host monotonic receive stamp), so the decoder is
// deterministic and replays a log exactly as it ran live. check() advances time without a frame
// (receive timeouts) to detect a silent sensor.
//
// Guarantee: an emitted sample has a finite rate with |rate| <= max_rate_radps and a stamp
// strictly later than the previous emitted one (the runtime refuses anything else); a reading
// that is saturated, implausible, duplicated or out of order is refused and counted, never
// emitted. Unlike wheel positions a rate is not cumulative, so a refused reading loses nothing
// but that one instant: there is no re-anchoring.
//
// Feed it every frame of a shared bus (the wheel encoder's too): frames that are not its own
// are counted as ignored and cost a few comparisons. Not thread-safe: one thread owns a decoder.
// No allocation, no system calls.
#pragma once

#include <cstdint>

#include "canopen/canopen.hpp"
#include "hal/can_bus.hpp"
#include "hal/status.hpp"
#include "hal/yaw_rate_sensor.hpp"

namespace poleslam::drivers::can_gyro {

using canopen::kCobHeartbeat;
using canopen::kCobTpdo1;
using canopen::NmtState;

struct Config {
  uint32_t cob_id = kCobTpdo1 + 5;  ///< 11-bit id of the rate TPDO (default TPDO1 of node 5)
  uint8_t rate_offset = 0;          ///< first data byte of the rate counts
  uint8_t rate_bits = 16;           ///< 16 or 32: little-endian two's complement
  /// rad/s per count. Default 0.01 deg/s per LSB (1.745e-4 rad/s): with 16 bits the range is
  /// +-327.67 deg/s (+-5.72 rad/s), typical of a MEMS yaw-rate sensor on a ground robot.
  double rate_lsb_radps = 1.7453292519943295e-4;
  /// +1: the sensor's z axis points up (positive counts = counter-clockwise seen from above).
  /// -1: mounted upside down / z axis pointing down.
  int8_t direction = +1;
  /// Data byte holding an 8-bit counter the sensor increments with every TPDO (wrapping 255 ->
  /// 0); -1 when the TPDO carries none. With it, duplicates, reordered and lost frames are
  /// detected exactly; without it only by receive stamp (and lost frames by expected_period_us).
  int8_t sequence_byte = -1;
  /// Nominal TPDO period (event timer). 0: unknown. Else, without a sequence byte, a gap above
  /// 1.5 periods counts the frames that should have arrived in it as missing.
  uint32_t expected_period_us = 0;
  uint32_t stale_timeout_us = 100000;  ///< no emitted sample for this long: stale. 0: off
  double max_rate_radps = 10.0;        ///< a reading with |rate| above this is implausible
  /// CANopen node id 1..127 whose heartbeat (0x700 + node_id) is listened to; 0: none.
  uint8_t node_id = 5;
  uint32_t heartbeat_timeout_us = 0;  ///< 0: heartbeat not required; else consumer time
  /// From the sensor's measurement to the frame's receive stamp (its low-pass filter and
  /// sampling delay, plus the bus), at most kMaxLatencyUs: each sample is stamped this much
  /// before its frame, so that the rate holds from when it was true (a late stamp lags every
  /// turn by it: 0.5 rad/s x 10 ms is 5 mrad per turn). Ordering, gaps and staleness stay on
  /// the receive stamps. A frame received within latency_us of the clock's zero is stamped 0.
  uint32_t latency_us = 0;
};

/// The largest Config::latency_us (a sensor whose data is older than this is not a yaw-rate
/// sensor for a moving robot).
constexpr uint32_t kMaxLatencyUs = 500000;

/// What the last on_frame()/check() call detected (the first fault when there were several; a
/// refusal of the frame wins over kMissing, which is informational).
enum class Fault : uint8_t {
  kNone,
  kIgnored,      ///< not a frame of this decoder (other id, extended, RTR, DLC > 8)
  kMalformed,    ///< our id with a DLC too short; a heartbeat with DLC != 1 or unknown state
  kDuplicate,    ///< sequence byte equal to the last one
  kMissing,      ///< frames never arrived before this one (the sample is still emitted)
  kOutOfOrder,   ///< sequence byte behind the last one, or stamped earlier than the last frame
  kSameStamp,    ///< stamped equal to the last frame: the runtime needs increasing stamps
  kImplausible,  ///< |rate| > max_rate_radps
  kSaturated,    ///< counts at the integer's extreme value: the true rate is unknown
  kStale,        ///< no sample for stale_timeout_us
  kDeadNode,     ///< heartbeat timeout or node not operational (its TPDOs are not trusted)
  kBootUp,       ///< the node announced a (re)boot: its sequence counter may have restarted
  kBusError,     ///< an error frame passed by (counted, otherwise ignored)
};
const char* to_string(Fault f);

struct GyroStats {
  uint64_t rate_frames = 0;   ///< classic data frames with cob_id (any content)
  uint64_t samples = 0;       ///< samples emitted (passed every check)
  uint64_t malformed = 0;     ///< rate TPDOs with a short DLC, bad heartbeat frames
  uint64_t duplicates = 0;    ///< TPDOs whose sequence byte repeats the last one
  uint64_t out_of_order = 0;  ///< TPDOs with the sequence byte behind, or stamped earlier
  uint64_t same_stamp = 0;    ///< TPDOs stamped equal to the last one (second one refused)
  uint64_t missing = 0;       ///< TPDOs that never arrived (sequence gap or time gap)
  uint64_t implausible = 0;   ///< readings refused for |rate| > max_rate_radps
  uint64_t saturated = 0;     ///< readings refused at the integer's extreme value
  uint64_t stale_events = 0;  ///< transitions into stale
  uint64_t dead_events = 0;   ///< transitions into heartbeat-dead / not operational
  uint64_t boot_ups = 0;      ///< boot-up heartbeats
  uint64_t heartbeats = 0;    ///< heartbeat frames of node_id (any content)
  uint64_t untrusted = 0;     ///< TPDOs dropped because the node is dead / not operational
  uint64_t ignored = 0;       ///< frames not addressed to this decoder (error frames included)
  uint64_t bus_errors = 0;    ///< error frames (also counted in ignored)
};

class GyroDecoder {
 public:
  /// The config is copied. Call validate() first: an invalid config makes every call return
  /// kInvalidArgument.
  explicit GyroDecoder(const Config& config);

  /// @return kOk or kInvalidArgument with *why (may be null) naming the field.
  static hal::Status validate(const Config& config, const char** why);

  /// Feeds one received frame (any frame of the bus).
  /// @return kOk: a new sample is in *out (out may not be null).
  ///         kWouldBlock: frame consumed, no sample: not ours (see stats().ignored), a
  ///                      heartbeat, or a reading refused for a counted reason (last_fault()).
  ///         kMalformed: a frame with our id but an impossible layout (counted).
  ///         kInvalidArgument: invalid config or null out.
  /// Staleness is not a return value here: see check(), healthy() and last_fault().
  hal::Status on_frame(const hal::CanFrame& frame, hal::YawRateSample* out);

  /// Advances time to now_us without a frame. @return kStale while the sensor is stale or its
  /// node dead, else kOk (also before the first sample, until stale_timeout_us has passed).
  hal::Status check(uint64_t now_us);

  /// Forgets the stamp and sequence references, staleness, heartbeat and time base (e.g. after
  /// the transport reconnected with a new time base). Stats are kept. The next sample may be
  /// stamped earlier than the last one emitted before the reset.
  void reset();

  Fault last_fault() const { return last_fault_; }
  const GyroStats& stats() const { return stats_; }
  bool healthy() const;  ///< a sample was emitted, not stale, node not dead
  bool stale() const { return stale_; }
  bool dead() const { return dead_; }  ///< heartbeat supervision failed or not operational
  NmtState nmt() const { return nmt_; }
  const Config& config() const { return config_; }

  /// rad/s for a signed count (direction and LSB applied).
  double counts_to_radps(int64_t counts) const;

 private:
  hal::Status handle_rate(const hal::CanFrame& f, hal::YawRateSample* out);
  hal::Status handle_heartbeat(const hal::CanFrame& f);
  int64_t read_counts(const hal::CanFrame& f) const;
  void update_liveness(uint64_t now_us);
  void forget_continuity();
  void note(Fault f);

  Config config_;
  bool config_ok_ = false;
  uint8_t min_dlc_ = 0;
  int64_t count_min_ = 0;  ///< saturation values of the configured integer width
  int64_t count_max_ = 0;
  GyroStats stats_;
  Fault last_fault_ = Fault::kNone;
  // Last frame of ours that passed the order checks (emitted or refused for its value).
  bool have_order_ = false;
  uint64_t last_order_us_ = 0;
  bool gap_ref_ = false;  ///< last_order_us_ may be used to count missing frames
  bool have_seq_ = false;
  uint8_t last_seq_ = 0;
  // Liveness
  bool seen_ = false;
  uint64_t last_sample_us_ = 0;
  bool stale_ = false;
  bool dead_ = false;
  bool heartbeat_seen_ = false;
  uint64_t last_heartbeat_us_ = 0;
  NmtState nmt_ = NmtState::kUnknown;
  canopen::FrameClock clock_;  ///< time base of the stamps fed
};

}  // namespace poleslam::drivers::can_gyro
