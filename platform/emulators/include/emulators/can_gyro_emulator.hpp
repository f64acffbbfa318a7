// emulators/can_gyro_emulator.hpp: plays a yaw-rate sensor (gyro) as a CANopen node: one rate
// TPDO per reading, in the layout drivers/can_gyro decodes (README there): signed counts of
// rate_lsb_radps, little-endian, at rate_offset, optionally an 8-bit sequence counter.
// Input: readings in rad/s (e.g. the simulator's SimTick::gyro_radps). Pure and deterministic:
// frames go into the caller's buffer; the caller sends them (hardware-in-the-loop, `poleslam
// hil`) or feeds a decoder.
#pragma once

#include <cstdint>

#include "hal/can_bus.hpp"

namespace poleslam::emulators {

struct CanGyroEmulatorConfig {
  uint32_t cob_id = 0x185;                        ///< TPDO1 of node 5
  uint8_t rate_offset = 0;                        ///< first data byte of the counts
  uint8_t rate_bits = 16;                         ///< 16 or 32
  double rate_lsb_radps = 1.7453292519943295e-4;  ///< 0.01 deg/s per count
  int8_t direction = +1;                          ///< counts = direction * rate / lsb
  int8_t sequence_byte = -1;                      ///< -1: none; else a counter at this byte
};

class CanGyroEmulator {
 public:
  explicit CanGyroEmulator(const CanGyroEmulatorConfig& config) : config_(config) {}

  /// The TPDO of one reading, stamped `stamp_us`. Counts are rounded to the nearest LSB and
  /// clamped one short of the integer's extremes (which a decoder reads as saturation).
  hal::CanFrame frame(double rate_radps, uint64_t stamp_us);

  uint64_t frames() const { return frames_; }

 private:
  CanGyroEmulatorConfig config_;
  uint8_t seq_ = 0;
  uint64_t frames_ = 0;
};

}  // namespace poleslam::emulators
