// libFuzzer: arbitrary CAN frames (and receive stamps that may go back) into the gyro decoder,
// under a configuration chosen by the first bytes. Properties: no crash, no UB; every emitted
// rate is finite with |rate| <= max_rate_radps, and emitted stamps strictly increase (between
// reset() calls, after which the decoder may start over).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "can_gyro/gyro_decoder.hpp"

namespace cg = poleslam::drivers::can_gyro;
using poleslam::hal::CanFrame;
using poleslam::hal::Status;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 3) return 0;
  cg::Config c;
  const uint8_t sel = data[0];
  c.rate_bits = (sel & 1) ? 32 : 16;
  c.rate_offset = static_cast<uint8_t>((data[1] & 7) % (9 - c.rate_bits / 8));
  if (sel & 2) {
    // A sequence byte outside the rate bytes (the first free one after them, else before).
    const int end = c.rate_offset + c.rate_bits / 8;
    c.sequence_byte = static_cast<int8_t>(end < 8 ? end : c.rate_offset - 1);
  }
  c.direction = (sel & 4) ? -1 : 1;
  c.expected_period_us = (sel & 8) ? 10000 : 0;
  c.stale_timeout_us = (sel & 16) ? 0 : 100000;
  if (sel & 32) c.heartbeat_timeout_us = 200000;
  c.node_id = (sel & 64) ? 5 : 0;
  if (c.node_id == 0) c.heartbeat_timeout_us = 0;
  // LSBs from tiny to absurd (1e300 overflows the product to infinity), limits likewise.
  static const double kLsb[4] = {1.7453292519943295e-4, 1e-6, 0.5, 1e300};
  static const double kMax[4] = {10.0, 1e-3, 1e6, 1.7e308};
  c.rate_lsb_radps = kLsb[data[2] & 3];
  c.max_rate_radps = kMax[(data[2] >> 2) & 3];
  if (cg::GyroDecoder::validate(c, nullptr) != Status::kOk) __builtin_trap();
  cg::GyroDecoder dec(c);
  static const uint32_t kIds[8] = {0x185, 0x185, 0x185, 0x705, 0x181, 0x182, 0x080, 0x185};
  uint64_t t = 1000000;
  bool have_last = false;
  uint64_t last_stamp = 0;
  for (size_t i = 3; i + 12 <= size; i += 12) {
    const uint8_t* p = data + i;
    CanFrame f;
    f.id = kIds[p[0] & 7];
    if (p[0] & 0x08) f.id |= CanFrame::kRtrFlag;
    if ((p[0] & 0x30) == 0x30) f.id = CanFrame::kErrorFlag | 0x40;
    if ((p[0] & 0x30) == 0x20) f.id |= CanFrame::kExtendedFlag;
    f.dlc = static_cast<uint8_t>(p[1] % 10);  // includes an illegal 9
    std::memcpy(f.data, p + 2, 8);
    // Mostly forward in time, sometimes back (a reordered receive path) or standing still.
    const uint64_t step = static_cast<uint64_t>(p[10]) * 256u + p[11];
    if ((p[0] & 0xC0) == 0x80 && t > step) {
      f.stamp_us = t - step;
    } else {
      t += step;
      f.stamp_us = t;
    }
    poleslam::hal::YawRateSample y;
    if (dec.on_frame(f, &y) == Status::kOk) {
      if (!std::isfinite(y.rate_radps) || !(std::fabs(y.rate_radps) <= c.max_rate_radps))
        __builtin_trap();
      if (have_last && y.stamp_us <= last_stamp) __builtin_trap();
      if (y.stamp_us != f.stamp_us) __builtin_trap();
      have_last = true;
      last_stamp = y.stamp_us;
    }
    if ((p[0] & 0xC0) == 0xC0) {
      if (p[1] >= 250) {
        dec.reset();
        have_last = false;
      } else {
        (void)dec.check(t);
      }
    }
  }
  return 0;
}
