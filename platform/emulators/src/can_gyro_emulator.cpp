#include "emulators/can_gyro_emulator.hpp"

#include <cmath>

namespace poleslam::emulators {

hal::CanFrame CanGyroEmulator::frame(double rate_radps, uint64_t stamp_us) {
  const bool wide = config_.rate_bits == 32;
  const double max_counts = wide ? 2147483646.0 : 32766.0;
  double c = std::round(config_.direction * rate_radps / config_.rate_lsb_radps);
  if (!(c <= max_counts)) c = max_counts;  // also a NaN reading: a device has no NaN to send
  if (c < -max_counts) c = -max_counts;
  const auto counts = static_cast<int32_t>(c);
  const auto raw = static_cast<uint32_t>(counts);
  hal::CanFrame f;
  f.id = config_.cob_id;
  const int width = wide ? 4 : 2;
  for (int i = 0; i < width; ++i) {
    f.data[config_.rate_offset + i] = static_cast<uint8_t>(raw >> (8 * i));
  }
  int dlc = config_.rate_offset + width;
  if (config_.sequence_byte >= 0) {
    f.data[config_.sequence_byte] = seq_++;
    if (config_.sequence_byte + 1 > dlc) dlc = config_.sequence_byte + 1;
  }
  f.dlc = static_cast<uint8_t>(dlc);
  f.stamp_us = stamp_us;
  ++frames_;
  return f;
}

}  // namespace poleslam::emulators
