// sick_lidar/lms2xx.hpp: SICK LMS2xx (LMS200/211/221/291) RS-232/RS-422 binary protocol.
//
// Telegram (both directions), multi-byte values little-endian:
//
//   offset  size  field    notes
//   0       1     STX      0x02
//   1       1     ADR      host -> LMS: 0x00 (or the unit address); LMS -> host: 0x80 | address
//   2       2     LEN      bytes of CMD + DATA (+ STATUS in LMS replies)
//   4       1     CMD      LMS replies use CMD | 0x80 (0x20 -> 0xA0, 0x30 -> 0xB0, 0x31 -> 0xB1)
//   5       n     DATA
//   4+LEN-1 1     STATUS   LMS replies only (bit 7: contamination warning, bits 0-2: error class)
//   4+LEN   2     CRC      CRC-16 over STX .. last DATA/STATUS byte (see lms2xx_crc16)
//
// Before a reply the LMS answers each host telegram with one byte: ACK 0x06 or NAK 0x15.
// The framer reports those single bytes as kAck / kNak events.
#pragma once

#include <cstddef>
#include <cstdint>

#include "hal/scan_frame.hpp"
#include "hal/status.hpp"
#include "sick_lidar/framing.hpp"

namespace poleslam::drivers::sick {

constexpr uint8_t kLmsStx = 0x02;
constexpr uint8_t kLmsAck = 0x06;
constexpr uint8_t kLmsNak = 0x15;
constexpr uint8_t kLmsReplyBit = 0x80;

/// LMS2xx command bytes (host -> LMS) and the replies they produce.
enum Lms2xxCommand : uint8_t {
  kLmsCmdModeSelect = 0x20,     ///< operating mode / baud rate; reply 0xA0
  kLmsCmdRequestValues = 0x30,  ///< one scan on request (data 0x01 = all values); reply 0xB0
  kLmsCmdStatusRequest = 0x31,  ///< status; reply 0xB1
  kLmsReplyModeSelect = 0xA0,
  kLmsReplyValues = 0xB0,
  kLmsReplyStatus = 0xB1,
};

/// Operating-mode byte of command 0x20.
enum Lms2xxMode : uint8_t {
  kLmsModeContinuousAll = 0x24,  ///< continuous output of all measured values
  kLmsModeOnRequest = 0x25,      ///< stop continuous output (values only on request)
  kLmsModeBaud38400 = 0x40,
  kLmsModeBaud19200 = 0x41,
  kLmsModeBaud9600 = 0x42,
  kLmsModeBaud500000 = 0x48,
};

/// SICK's CRC-16 for LMS telegrams: polynomial 0x8005, start 0, and each step XORs the current
/// byte with the previous byte in the high half (not a textbook CRC; do not replace it).
uint16_t lms2xx_crc16(const uint8_t* data, size_t len);

/// Mode byte for a line speed. @return kOk and *mode, or kInvalidArgument for other speeds.
hal::Status lms2xx_baud_mode(uint32_t baud, uint8_t* mode);

/// Builds one telegram (STX, ADR, LEN, CMD, DATA, CRC) into out[0..cap).
/// @return bytes written, or 0 when `cap` is too small or data_len > 1024.
size_t encode_lms2xx(uint8_t address, uint8_t command, const uint8_t* data, size_t data_len,
                     uint8_t* out, size_t cap);
/// Same, for a device reply: appends the STATUS byte inside LEN (used by the emulator).
size_t encode_lms2xx_reply(uint8_t address, uint8_t command, const uint8_t* data, size_t data_len,
                           uint8_t status, uint8_t* out, size_t cap);

/// Host commands. Each returns bytes written (0 if cap too small).
size_t encode_lms2xx_status_request(uint8_t* out, size_t cap);      // 02 00 01 00 31 ..
size_t encode_lms2xx_mode(uint8_t mode, uint8_t* out, size_t cap);  // 02 00 02 00 20 mm ..
size_t encode_lms2xx_request_scan(uint8_t* out, size_t cap);        // 02 00 02 00 30 01 ..

/// Incremental framer. Fixed buffer; accepts bytes in any split; no allocation.
/// Not thread-safe (one owner).
class Lms2xxFramer : private detail::InPlaceFramer {
 public:
  static constexpr size_t kMaxTelegram = 2048;  ///< 721 values = 1450 bytes; LEN beyond is noise

  /// `accept_replies`: true on the host side (ADR bit 7 set, CMD bit 7 set), false on the
  /// device side (emulator: ADR and CMD bit 7 clear).
  explicit Lms2xxFramer(bool accept_replies = true) : replies_(accept_replies) {}

  /// Consumes bytes from *data (advancing *data and *len) until an event happens.
  /// On kTelegram, telegram() holds the whole telegram (STX .. CRC) until the next feed().
  FrameEvent feed(const uint8_t** data, size_t* len);
  TelegramView telegram() const { return {buf_ + out_start_, out_size_}; }
  using InPlaceFramer::stats;
  /// Drops buffered bytes (after a reconnect or a baud change).
  using InPlaceFramer::reset;

 private:
  FrameEvent scan();
  bool replies_;
  uint8_t buf_[2 * kMaxTelegram];
};

/// A parsed telegram (views into the framer buffer).
struct Lms2xxTelegram {
  uint8_t address = 0;
  uint8_t command = 0;
  const uint8_t* data = nullptr;  ///< DATA bytes (after CMD, before STATUS)
  size_t data_len = 0;
  uint8_t status = 0;  ///< STATUS byte (replies only)
  bool has_status = false;
};

/// Splits a framed telegram (as returned by Lms2xxFramer). `is_reply` selects whether the last
/// LEN byte is a STATUS byte. @return kOk, kMalformed, kBadChecksum.
hal::Status parse_lms2xx(TelegramView t, bool is_reply, Lms2xxTelegram* out);

/// How bits 13-15 of each measured value are read (set by the LMS "measuring mode", which this
/// driver never changes; configure it to match the device).
enum class Lms2xxUpperBits : uint8_t {
  kIgnore,           ///< keep the distance only
  kFieldsDazzle,     ///< bit 13 field A, bit 14 field B, bit 15 dazzle
  kReflectorBit,     ///< bit 13 reflector (thesis robot), bits 14/15 fields
  kReflectorLevels,  ///< bits 13-15: reflectivity 0..7, reflective when >= reflector_min_level
};

struct Lms2xxDecodeOptions {
  Lms2xxUpperBits upper_bits = Lms2xxUpperBits::kReflectorBit;
  uint8_t reflector_min_level = 1;  ///< for kReflectorLevels
  /// Angular field in degrees; 0 = infer from the value count (181/361/721 -> 180,
  /// 101/201/401 -> 100). Beam 0 is on the right (SICK 0 deg); the scanner frame has x forward.
  float field_deg = 0.0f;
};

/// Decodes the DATA of a 0xB0 reply into *out (beams, flags; counters and stamps untouched).
///
///   DATA offset  size   field
///   0            2      header word: bits 0-9 value count, bit 10 reserved,
///                       bits 11-12 partial-scan index (x 0.25 deg), bit 13 partial scan,
///                       bits 14-15 unit (00 cm, 01 mm)
///   2            2*n    values: bits 0-12 distance, bits 13-15 field/reflector bits
///   2+2*n        ...    optional extras (scan index with real-time indices): ignored
///
/// Distance codes 0x1FF7..0x1FFF are not distances: 0x1FFF and 0x1FF7 over range (no echo /
/// above maximum), 0x1FFE dazzled, the rest (operation overflow 0x1FFD, S/N too small 0x1FFB,
/// channel error 0x1FFA, ...) invalid. Distance 0 is invalid too.
/// @return kOk, kMalformed (short data, unknown unit), kOverflow (more beams than ScanFrame holds).
hal::Status decode_lms2xx_scan(const uint8_t* data, size_t len, const Lms2xxDecodeOptions& opt,
                               hal::ScanFrame* out);

/// First fields of the 0xB1 status reply.
struct Lms2xxStatus {
  char software_version[8] = {};  ///< 7 ASCII bytes, NUL-terminated
  uint8_t operating_mode = 0;
  uint8_t status = 0;
};
hal::Status decode_lms2xx_status(const uint8_t* data, size_t len, Lms2xxStatus* out);

}  // namespace poleslam::drivers::sick
