// emulators/can_encoder_emulator.hpp: plays a robot's two wheel encoders as CANopen drives on
// a CAN bus: SYNC (optional, with counter), one TPDO per drive per tick carrying the position
// counts (layout as in drivers/can_encoder/README.md), heartbeats, and injected faults.
//
// Input: a sequence of cumulative wheel angles (rad at the wheel, forward positive), e.g. the
// simulator's SimTick::left/right_wheel_angle_rad (see sample_from_tick()). Output: frames with
// emulated stamps (SYNC at the sample's stamp, TPDOs a configurable delay later), either into a
// caller buffer (step(): pure, for logs and direct decoding) or onto a hal::CanBus
// (send_step(): live, for UDP / SocketCAN hardware-in-the-loop runs).
// Not thread-safe; deterministic (no clocks, no randomness).
#pragma once

#include <cstddef>
#include <cstdint>

#include "hal/can_bus.hpp"
#include "hal/status.hpp"

namespace poleslam::emulators {

struct EncoderSample {
  uint64_t stamp_us = 0;
  double left_angle_rad = 0.0;  ///< cumulative, forward positive
  double right_angle_rad = 0.0;
};

/// Works for sim::SimTick (and anything with the same field names) without linking the sim.
template <typename Tick>
EncoderSample sample_from_tick(const Tick& t) {
  return EncoderSample{t.stamp_us, t.left_wheel_angle_rad, t.right_wheel_angle_rad};
}

struct EmulatedDrive {
  uint8_t node_id = 1;
  uint8_t position_offset = 0;
  uint8_t position_bits = 32;  ///< 16, 24 or 32
  int8_t direction = +1;       ///< counts = direction * angle * cpr * gear / 2pi
  double counts_per_rev = 4096.0;
  double gear_ratio = 1.0;
  int8_t sequence_byte = -1;     ///< -1: none; else an 8-bit per-TPDO counter at this byte
  uint32_t initial_counts = 0;   ///< counter value at angle 0 (set near 2^bits to force wraps)
  uint32_t tpdo_delay_us = 300;  ///< TPDO stamp after the tick's SYNC
};

struct CanEncoderEmulatorConfig {
  EmulatedDrive left;
  EmulatedDrive right{2, 0, 32, -1, 4096.0, 1.0, -1, 0, 500};
  bool send_sync = true;
  bool sync_has_counter = true;
  uint8_t sync_counter_overflow = 240;
  uint16_t sequence_modulo = 256;
  uint32_t heartbeat_period_us = 100000;  ///< 0: no heartbeat
  uint32_t heartbeat_delay_us = 700;      ///< heartbeat stamp after the tick's SYNC
};

enum class InjectedFault : uint8_t {
  kDrop,            ///< the wheel's TPDO is lost on the bus (the drive counted it)
  kDuplicate,       ///< the wheel's TPDO arrives twice
  kReorder,         ///< the TPDO of tick `at` arrives after the TPDO of tick at+1
  kJump,            ///< position counts + jump_counts while active (glitch or, long, reset)
  kSilence,         ///< the drive sends nothing (no TPDO, no heartbeat) while active
  kBootUp,          ///< the drive reboots at `at`: boot-up heartbeat, counter restarts
  kNotOperational,  ///< heartbeat reports pre-operational and no TPDO while active
  kDropSync,        ///< SYNC frame lost (drives still latched; the host misses it)
  kDuplicateSync,   ///< SYNC frame arrives twice
};

struct FaultSpec {
  InjectedFault kind = InjectedFault::kDrop;
  int side = 0;          ///< 0 left, 1 right (ignored for SYNC faults)
  uint64_t at_tick = 0;  ///< first tick (0-based count of step() calls)
  uint32_t ticks = 1;    ///< how many ticks it lasts
  int32_t jump_counts = 100000;
};

class CanEncoderEmulator {
 public:
  static constexpr size_t kMaxFramesPerStep = 12;
  static constexpr size_t kMaxFaults = 16;

  explicit CanEncoderEmulator(const CanEncoderEmulatorConfig& config);

  /// Schedules a fault. @return kOk or kOverflow (more than kMaxFaults).
  hal::Status inject(const FaultSpec& fault);

  /// Emits the frames of one tick into out[0..cap). @return frame count, or 0 when cap is
  /// smaller than kMaxFramesPerStep (nothing is emitted, the tick is not consumed).
  size_t step(const EncoderSample& sample, hal::CanFrame* out, size_t cap);

  /// step() and send every frame on `bus`. @return kOk or the first failing send's status
  /// (the remaining frames of the tick are still attempted).
  hal::Status send_step(const EncoderSample& sample, hal::CanBus& bus, uint32_t timeout_us);

  /// Position counts a drive reports for a cumulative angle (no faults applied).
  uint32_t counts_for(int side, double angle_rad) const;

  uint64_t ticks() const { return tick_; }

 private:
  bool active(InjectedFault kind, int side) const;
  void make_tpdo(int side, double angle_rad, uint64_t stamp_us, hal::CanFrame* f);

  CanEncoderEmulatorConfig config_;
  FaultSpec faults_[kMaxFaults];
  size_t fault_count_ = 0;
  uint64_t tick_ = 0;
  uint64_t next_heartbeat_us_ = 0;
  bool heartbeat_started_ = false;
  uint8_t sync_counter_ = 0;
  uint8_t seq_[2] = {0, 0};
  double angle_offset_[2] = {0.0, 0.0};  ///< angle at the last boot-up
  bool held_valid_[2] = {false, false};  ///< reordered TPDO waiting for the next tick
  hal::CanFrame held_[2];
};

}  // namespace poleslam::emulators
