// libFuzzer: arbitrary CAN frames into the wheel encoder decoder. Properties: no crash, no UB;
// every emitted increment is finite, has dt_s > 0, monotonic stamps, and a rotation no faster
// than the configured maximum speed allows (plus the per-sample slack).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "can_encoder/encoder_decoder.hpp"

namespace ce = poleslam::drivers::can_encoder;
using poleslam::hal::CanFrame;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 2) return 0;
  ce::Config c;
  const uint8_t sel = data[0];
  c.pairing = (sel & 1) ? ce::Pairing::kFreeRunning : ce::Pairing::kSync;
  c.sync_has_counter = (sel & 2) != 0;
  if (sel & 4) {
    c.left.sequence_byte = 7;
    c.right.sequence_byte = 7;
  }
  c.left.position_bits = (sel & 8) ? 16 : 32;
  c.right.position_bits = (sel & 16) ? 24 : 32;
  c.right.direction = -1;
  c.heartbeat_timeout_us = (sel & 32) ? 200000 : 0;
  c.sync_counter_overflow = static_cast<uint8_t>(2 + data[1] % 239);
  if (ce::EncoderDecoder::validate(c, nullptr) != poleslam::hal::Status::kOk) __builtin_trap();
  ce::EncoderDecoder dec(c);
  static const uint32_t kIds[8] = {0x080, 0x181, 0x182, 0x701, 0x702, 0x181, 0x182, 0x123};
  uint64_t t = 1000000;
  uint64_t last_stamp = 0;
  size_t samples = 0;
  for (size_t i = 2; i + 12 <= size; i += 12) {
    const uint8_t* p = data + i;
    CanFrame f;
    f.id = kIds[p[0] & 7];
    if (p[0] & 0x08) f.id |= CanFrame::kRtrFlag;
    if (p[0] & 0x10) f.id = CanFrame::kErrorFlag | 0x40;
    if ((p[0] & 0xE0) == 0xE0) f.id = (static_cast<uint32_t>(p[2]) << 3) | (p[3] & 7);
    f.dlc = static_cast<uint8_t>(p[1] % 10);  // includes an illegal 9
    std::memcpy(f.data, p + 2, 8);
    t += static_cast<uint64_t>(p[10]) * 256u + p[11];
    f.stamp_us = t;
    ++samples;
    poleslam::hal::WheelIncrement w;
    if (dec.on_frame(f, &w) == poleslam::hal::Status::kOk) {
      if (!std::isfinite(w.left_rad) || !std::isfinite(w.right_rad) || !(w.dt_s > 0.0))
        __builtin_trap();
      if (w.stamp_us < last_stamp) __builtin_trap();
      last_stamp = w.stamp_us;
      // Free-running: a wheel's samples may precede the pair instants by up to the window.
      const double window_s =
          c.pairing == ce::Pairing::kFreeRunning ? 2e-6 * c.pair_window_us : 0.0;
      const double bound = c.max_wheel_speed_radps * (w.dt_s + window_s) +
                           c.jump_slack_rad * static_cast<double>(samples) + 1e-9;
      if (std::fabs(w.left_rad) > bound || std::fabs(w.right_rad) > bound) __builtin_trap();
    }
    if ((p[0] & 0xE0) == 0xC0) (void)dec.check(t);
  }
  return 0;
}
