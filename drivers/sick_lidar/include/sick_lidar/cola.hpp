// sick_lidar/cola.hpp: SICK CoLa A (ASCII) and CoLa B (binary) telegrams, LMDscandata.
//
// CoLa B frame:  02 02 02 02 | LEN (uint32 big-endian, payload bytes) | payload | XOR
//                XOR = exclusive-or of every payload byte.
// CoLa A frame:  02 | payload (printable ASCII, tokens separated by one space) | 03
//                no checksum; numbers are hex without leading zeros (signed values may be
//                decimal with a leading '+'/'-'); strings are "<hex length> <chars>" and may
//                contain spaces.
// Payload of both: "<command type> <command name> <parameters>", e.g. "sSN LMDscandata ...".
// In CoLa B the parameters after the name (and its one space) are binary, big-endian.
#pragma once

#include <cstddef>
#include <cstdint>

#include "hal/scan_frame.hpp"
#include "hal/status.hpp"
#include "sick_lidar/framing.hpp"

namespace poleslam::drivers::sick {

enum class ColaVariant : uint8_t { kA, kB };

/// CoLa B framer. Fixed buffer; bytes in any split; a bad XOR discards only the first STX so
/// a telegram starting inside the rejected one is still found.
///
/// Line noise on the LEN field: a length that is wrong but below kMaxPayload would make the
/// framer wait for up to 16 KB (about ten scans of an LMS1xx, a second) before the XOR shows
/// it, holding every good telegram behind it that long (and an adapter's watchdog would drop
/// them). So while a claimed telegram is incomplete the framer looks inside the bytes it has
/// for the header of another telegram (sync, plausible length, payload starting with 's', the
/// first letter of every CoLa command type); finding one, it rejects the claimed start at
/// once (kRejected, counted in stats().rejected and stats().false_lengths) and goes on.
class ColaBFramer : private detail::InPlaceFramer {
 public:
  static constexpr size_t kMaxPayload = 16384;  ///< LMS5xx 5-echo scans stay below this

  /// Consumes bytes until an event. On kTelegram, telegram() is the PAYLOAD (no header/XOR).
  FrameEvent feed(const uint8_t** data, size_t* len);
  TelegramView telegram() const { return {buf_ + out_start_, out_size_}; }
  /// Drops buffered bytes; the counters stay (monotonic).
  void reset();
  using InPlaceFramer::stats;

 private:
  FrameEvent scan();
  /// True when another telegram's header lies inside the incomplete one at start_.
  bool header_inside();
  uint8_t buf_[2 * (kMaxPayload + 9)];
  size_t probe_offset_ = 0;  ///< from start_: where header_inside() goes on
};

/// CoLa A framer: STX ... ETX. A second STX before the ETX abandons the torn telegram
/// (counted in stats().rejected); a telegram longer than kMaxPayload is dropped (oversize).
class ColaAFramer {
 public:
  static constexpr size_t kMaxPayload = 32768;  ///< ASCII is about 2.3x the binary size

  FrameEvent feed(const uint8_t** data, size_t* len);
  TelegramView telegram() const { return {buf_, out_size_}; }  ///< payload without STX/ETX
  const FramerStats& stats() const { return stats_; }
  void reset();

 private:
  uint8_t buf_[kMaxPayload];
  size_t size_ = 0;
  size_t out_size_ = 0;
  bool in_telegram_ = false;
  bool overflowed_ = false;
  bool delivered_ = false;
  FramerStats stats_;
};

/// XOR of bytes (the CoLa B checksum).
uint8_t cola_b_xor(const uint8_t* data, size_t len);

/// Wraps a payload in a CoLa B / CoLa A frame. @return bytes written, 0 if `cap` is too small.
size_t frame_cola_b(const uint8_t* payload, size_t len, uint8_t* out, size_t cap);
size_t frame_cola_a(const uint8_t* payload, size_t len, uint8_t* out, size_t cap);

/// Host commands as complete frames. Only these are ever sent; none changes a device setting.
///   login:      sMN SetAccessMode <level uint8> <password hash uint32>   (reply sAN SetAccessMode
///   1) stream:     sEN LMDscandata <0|1>                                    (reply sEA LMDscandata
///   x) one scan:   sRN LMDscandata                                          (reply sRA LMDscandata
///   ..)
/// Authorised client (level 3) default password hash is 0xF4724744.
size_t encode_cola_login(ColaVariant v, uint8_t level, uint32_t password_hash, uint8_t* out,
                         size_t cap);
size_t encode_cola_scan_stream(ColaVariant v, bool enable, uint8_t* out, size_t cap);
size_t encode_cola_request_scan(ColaVariant v, uint8_t* out, size_t cap);

/// Command type and name of a payload, and where the parameters start.
struct ColaMessage {
  char type[4] = {};                ///< "sAN", "sEA", "sRA", "sSN", "sFA", ...
  char name[32] = {};               ///< "LMDscandata", "SetAccessMode", ...
  const uint8_t* params = nullptr;  ///< after the name and its separating space (may be empty)
  size_t params_len = 0;
};
/// @return kOk, kMalformed (no type/name).
hal::Status parse_cola_message(const uint8_t* payload, size_t len, ColaMessage* out);

/// The first parameter of a short reply (sAN SetAccessMode x, sEA LMDscandata x, sFA x) as an
/// unsigned value: CoLa B reads one byte (two for sFA), CoLa A one hex token.
hal::Status cola_first_param(ColaVariant v, const ColaMessage& m, uint32_t* value);

/// One output channel of LMDscandata (16-bit or 8-bit data).
struct ColaChannel {
  char name[6] = {};          ///< "DIST1", "RSSI1", ...
  float scale_factor = 1.0f;  ///< value * scale_factor + scale_offset (DIST: mm)
  float scale_offset = 0.0f;
  int32_t start_angle = 0;    ///< 1/10000 deg, SICK frame (90 deg = straight ahead)
  uint16_t angular_step = 0;  ///< 1/10000 deg
  uint16_t count = 0;         ///< number of data values
  uint8_t bits = 16;          ///< 16 or 8
};

/// Every LMDscandata header field, in the order SICK sends them.
struct LmdScanData {
  static constexpr size_t kMaxChannels = 8;
  static constexpr size_t kMaxEncoders = 4;
  char command_type[4] = {};  ///< "sSN" (stream) or "sRA" (on request)
  uint16_t version_number = 0;
  uint16_t device_number = 0;
  uint32_t serial_number = 0;
  uint8_t device_status[2] = {};  ///< (0,0) ok; (1,0) during start-up
  uint16_t telegram_counter = 0;
  uint16_t scan_counter = 0;
  uint32_t time_since_startup_us = 0;
  uint32_t time_of_transmission_us = 0;
  uint8_t input_status[2] = {};
  uint8_t output_status[2] = {};
  uint16_t reserved_byte_a = 0;
  uint32_t scan_frequency = 0;         ///< 1/100 Hz
  uint32_t measurement_frequency = 0;  ///< 100 Hz
  uint16_t encoder_count = 0;
  struct Encoder {
    uint32_t position = 0;  ///< ticks
    uint16_t speed = 0;     ///< ticks/mm
  } encoders[kMaxEncoders];
  uint16_t channel16_count = 0;
  ColaChannel channels16[kMaxChannels];
  uint16_t channel8_count = 0;
  ColaChannel channels8[kMaxChannels];
  // Optional blocks after the channels (each preceded by a uint16 0/1 flag).
  bool has_position = false;
  float position_x = 0, position_y = 0, position_z = 0;
  float rotation_x = 0, rotation_y = 0, rotation_z = 0;
  uint8_t rotation_type = 0;
  bool has_name = false;
  char device_name[33] = {};  ///< length-prefixed string (may contain spaces)
  bool has_comment = false;
  char comment[129] = {};
  bool has_time = false;
  uint16_t year = 0;
  uint8_t month = 0, day = 0, hour = 0, minute = 0, second = 0;
  uint32_t microsecond = 0;
  bool has_event = false;
  char event_type[5] = {};  ///< "FDIN"
  uint32_t event_encoder_position = 0;
  uint32_t event_time_us = 0;
  int32_t event_angle = 0;    ///< 1/10000 deg
  size_t trailing_bytes = 0;  ///< bytes after the last known block (tolerated)
};

struct ColaDecodeOptions {
  /// Beams whose RSSI1 value is >= this are flagged kBeamReflective (0 disables).
  uint16_t rssi_reflective_threshold = 0;
  /// Added to the SICK angle to get the scanner frame (x forward): SICK 90 deg = forward.
  float angle_offset_deg = -90.0f;
};

/// Decodes an LMDscandata payload ("sSN LMDscandata ..." or "sRA LMDscandata ...").
/// Fills *meta with every header field and *out (if not null) with DIST1 -> range_m (mm -> m
/// after scale/offset; value 0 -> no kBeamValid), RSSI1 -> rssi[] and the threshold flag,
/// counters, device_time_raw_us (time since start-up) and scan frequency. host_stamp_us,
/// device_stamp_us and dropped_before are left for the adapter.
/// @return kOk; kUnsupported (another command); kMalformed (short, bad token, no DIST
///         channel); kOverflow (more channels or beams than the fixed capacity).
hal::Status decode_lmdscandata(ColaVariant v, const uint8_t* payload, size_t len,
                               const ColaDecodeOptions& opt, LmdScanData* meta,
                               hal::ScanFrame* out);

}  // namespace poleslam::drivers::sick
