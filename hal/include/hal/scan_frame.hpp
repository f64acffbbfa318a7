// hal/scan_frame.hpp: one LIDAR revolution, as any scanner driver delivers it.
//
// Fixed capacity (no allocation): 2048 beams covers every SICK model we target
// (LMS2xx 361/401/721, LMS1xx 541/1081, TiM 811, LMS5xx up to 1141).
#pragma once

#include <cstdint>

namespace poleslam::hal {

/// Per-beam flag bits.
enum BeamFlags : uint8_t {
  kBeamValid = 0x01,       ///< range_m holds a measurement
  kBeamReflective = 0x02,  ///< reflector bit set (LMS2xx) or RSSI above threshold (CoLa)
  kBeamDazzled = 0x04,     ///< device reported dazzling / blinding
  kBeamOverRange = 0x08,   ///< nothing within range (no echo)
  kBeamInvalid = 0x10,     ///< device reported a measurement error for this beam
};

struct ScanFrame {
  static constexpr uint32_t kMaxBeams = 2048;

  uint64_t host_stamp_us = 0;       ///< host monotonic time when the telegram completed
  uint64_t device_stamp_us = 0;     ///< device clock unwrapped to 64 bit (0 if the device has none)
  uint32_t device_time_raw_us = 0;  ///< the 32-bit device counter as sent (wraps every 71.6 min)
  uint32_t scan_counter = 0;        ///< device scan counter (as sent, 16 or 32 bit)
  uint32_t telegram_counter = 0;    ///< device telegram counter (CoLa) or 0
  uint32_t dropped_before = 0;      ///< scans missed between the previous frame and this one
  float start_angle_rad = 0.0f;     ///< angle of beam 0 in the scanner frame (x forward, CCW+)
  float step_rad = 0.0f;            ///< angle between consecutive beams (may be negative)
  float scan_frequency_hz = 0.0f;   ///< device-reported, 0 if unknown
  uint16_t beam_count = 0;
  bool has_rssi = false;     ///< rssi[] is meaningful
  float range_m[kMaxBeams];  ///< metres; meaningful where flags has kBeamValid
  uint16_t rssi[kMaxBeams];  ///< raw device intensity (CoLa RSSI channel)
  uint8_t flags[kMaxBeams];  ///< BeamFlags
};

}  // namespace poleslam::hal
