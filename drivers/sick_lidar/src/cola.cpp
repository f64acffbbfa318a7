#include "sick_lidar/cola.hpp"

#include <cstring>

#include "units/angle.hpp"

namespace poleslam::drivers::sick {

using hal::Status;

namespace {
constexpr uint8_t kStx = 0x02;
constexpr uint8_t kEtx = 0x03;
}  // namespace

// ---------------------------------------------------------------------------------------------
// Framers

FrameEvent ColaBFramer::feed(const uint8_t** data, size_t* len) {
  return feed_in_place(buf_, sizeof(buf_), data, len, [this] { return scan(); });
}

namespace {
bool cola_b_sync(const uint8_t* p) {
  return p[0] == kStx && p[1] == kStx && p[2] == kStx && p[3] == kStx;
}
uint32_t cola_b_length(const uint8_t* p) {
  return (static_cast<uint32_t>(p[4]) << 24) | (static_cast<uint32_t>(p[5]) << 16) |
         (static_cast<uint32_t>(p[6]) << 8) | p[7];
}
}  // namespace

void ColaBFramer::reset() {
  InPlaceFramer::reset();
  probe_offset_ = 0;
}

FrameEvent ColaBFramer::scan() {
  while (start_ < end_) {
    const size_t avail = end_ - start_;
    bool sync = true;
    for (size_t i = 0; i < 4 && i < avail; ++i) sync = sync && buf_[start_ + i] == kStx;
    probe_offset_ = avail < 8 ? 0 : probe_offset_;
    if (!sync) {
      ++start_;
      ++stats_.bytes_discarded;
      probe_offset_ = 0;
      continue;
    }
    if (avail < 8) return FrameEvent::kNeedMore;
    const uint32_t len = cola_b_length(buf_ + start_);
    if (len == 0 || len > kMaxPayload) {
      if (len > kMaxPayload) ++stats_.oversize;
      ++start_;
      ++stats_.bytes_discarded;
      probe_offset_ = 0;
      continue;
    }
    const size_t total = 8 + static_cast<size_t>(len) + 1;
    if (avail < total) {
      if (!header_inside()) return FrameEvent::kNeedMore;
      ++stats_.false_lengths;
      probe_offset_ = 0;
      return reject_first_byte();
    }
    probe_offset_ = 0;
    if (cola_b_xor(buf_ + start_ + 8, len) != buf_[start_ + 8 + len]) return reject_first_byte();
    return deliver(start_ + 8, len, total);
  }
  return drained();
}

bool ColaBFramer::header_inside() {
  // Each buffered byte is probed once while the claimed telegram waits (probe_offset_ is
  // relative to start_, which compaction moves).
  size_t q = start_ + (probe_offset_ > 0 ? probe_offset_ : 1);
  for (; q + 9 <= end_; ++q) {
    if (!cola_b_sync(buf_ + q)) continue;
    const uint32_t len = cola_b_length(buf_ + q);
    // Every CoLa payload starts with its command type ("sSN", "sEA", "sFA", ...). Nine bytes
    // 02 02 02 02 00 00 0x xx 's' inside a real telegram's binary payload are not expected
    // in any scan (about 2^-60 per position for random data).
    if (len != 0 && len <= kMaxPayload && buf_[q + 8] == 's') return true;
  }
  probe_offset_ = q - start_;
  return false;
}

void ColaAFramer::reset() {
  size_ = out_size_ = 0;
  in_telegram_ = overflowed_ = delivered_ = false;
}

FrameEvent ColaAFramer::feed(const uint8_t** data, size_t* len) {
  if (delivered_) {
    delivered_ = false;
    size_ = 0;
    out_size_ = 0;
  }
  while (*len > 0) {
    const uint8_t b = **data;
    ++*data;
    --*len;
    if (!in_telegram_) {
      if (b == kStx) {
        in_telegram_ = true;
        size_ = 0;
        overflowed_ = false;
      } else {
        ++stats_.bytes_discarded;
      }
      continue;
    }
    if (b == kStx) {  // a new start before ETX: the previous telegram was torn
      stats_.bytes_discarded += size_ + 1;
      const bool was_overflow = overflowed_;
      size_ = 0;
      overflowed_ = false;
      if (!was_overflow) {
        ++stats_.rejected;
        return FrameEvent::kRejected;
      }
      continue;
    }
    if (b == kEtx) {
      in_telegram_ = false;
      if (overflowed_) {
        stats_.bytes_discarded += 2;  // STX + ETX of the oversized telegram
        overflowed_ = false;
        size_ = 0;
        continue;
      }
      out_size_ = size_;
      delivered_ = true;
      ++stats_.telegrams;
      return FrameEvent::kTelegram;
    }
    if (overflowed_) {
      ++stats_.bytes_discarded;
    } else if (size_ < kMaxPayload) {
      buf_[size_++] = b;
    } else {
      overflowed_ = true;
      ++stats_.oversize;
      stats_.bytes_discarded += size_ + 1;
      size_ = 0;
    }
  }
  return FrameEvent::kNeedMore;
}

uint8_t cola_b_xor(const uint8_t* data, size_t len) {
  uint8_t x = 0;
  for (size_t i = 0; i < len; ++i) x = static_cast<uint8_t>(x ^ data[i]);
  return x;
}

size_t frame_cola_b(const uint8_t* payload, size_t len, uint8_t* out, size_t cap) {
  if (len == 0 || len > ColaBFramer::kMaxPayload || cap < len + 9) return 0;
  out[0] = out[1] = out[2] = out[3] = kStx;
  out[4] = static_cast<uint8_t>(len >> 24);
  out[5] = static_cast<uint8_t>(len >> 16);
  out[6] = static_cast<uint8_t>(len >> 8);
  out[7] = static_cast<uint8_t>(len);
  std::memmove(out + 8, payload, len);
  out[8 + len] = cola_b_xor(out + 8, len);
  return len + 9;
}

size_t frame_cola_a(const uint8_t* payload, size_t len, uint8_t* out, size_t cap) {
  if (len == 0 || len > ColaAFramer::kMaxPayload || cap < len + 2) return 0;
  std::memmove(out + 1, payload, len);
  out[0] = kStx;
  out[len + 1] = kEtx;
  return len + 2;
}

namespace {
size_t frame(ColaVariant v, const uint8_t* payload, size_t len, uint8_t* out, size_t cap) {
  return v == ColaVariant::kB ? frame_cola_b(payload, len, out, cap)
                              : frame_cola_a(payload, len, out, cap);
}
size_t put_str(uint8_t* dst, size_t pos, size_t cap, const char* s) {
  const size_t n = std::strlen(s);
  if (pos + n > cap) return cap + 1;
  std::memcpy(dst + pos, s, n);
  return pos + n;
}
constexpr char kHex[] = "0123456789ABCDEF";
}  // namespace

size_t encode_cola_login(ColaVariant v, uint8_t level, uint32_t password_hash, uint8_t* out,
                         size_t cap) {
  uint8_t p[64];
  size_t n = put_str(p, 0, sizeof(p), "sMN SetAccessMode ");
  if (v == ColaVariant::kB) {
    p[n++] = level;
    for (int s = 24; s >= 0; s -= 8) p[n++] = static_cast<uint8_t>(password_hash >> s);
  } else {
    p[n++] = static_cast<uint8_t>(kHex[(level >> 4) & 0xF]);
    p[n++] = static_cast<uint8_t>(kHex[level & 0xF]);
    p[n++] = ' ';
    for (int s = 28; s >= 0; s -= 4)
      p[n++] = static_cast<uint8_t>(kHex[(password_hash >> s) & 0xF]);
  }
  return frame(v, p, n, out, cap);
}

size_t encode_cola_scan_stream(ColaVariant v, bool enable, uint8_t* out, size_t cap) {
  uint8_t p[32];
  size_t n = put_str(p, 0, sizeof(p), "sEN LMDscandata ");
  p[n++] = v == ColaVariant::kB ? static_cast<uint8_t>(enable ? 1 : 0)
                                : static_cast<uint8_t>(enable ? '1' : '0');
  return frame(v, p, n, out, cap);
}

size_t encode_cola_request_scan(ColaVariant v, uint8_t* out, size_t cap) {
  uint8_t p[32];
  const size_t n = put_str(p, 0, sizeof(p), "sRN LMDscandata");
  return frame(v, p, n, out, cap);
}

Status parse_cola_message(const uint8_t* payload, size_t len, ColaMessage* out) {
  if (payload == nullptr || out == nullptr) return Status::kInvalidArgument;
  size_t i = 0;
  size_t t = 0;
  while (i < len && payload[i] != ' ') {
    if (t >= sizeof(out->type) - 1) return Status::kMalformed;
    out->type[t++] = static_cast<char>(payload[i++]);
  }
  out->type[t] = '\0';
  if (t == 0 || i >= len) return Status::kMalformed;
  ++i;  // the space
  size_t k = 0;
  while (i < len && payload[i] != ' ') {
    if (k >= sizeof(out->name) - 1) return Status::kMalformed;
    out->name[k++] = static_cast<char>(payload[i++]);
  }
  out->name[k] = '\0';
  if (k == 0) return Status::kMalformed;
  if (i < len) ++i;
  out->params = payload + i;
  out->params_len = len - i;
  return Status::kOk;
}

// ---------------------------------------------------------------------------------------------
// Field readers: one decoder body, two encodings.

namespace {

/// A 32-bit field read as uint32 and reinterpreted: INT as two's complement, REAL as its
/// IEEE-754 bits (CoLa A sends both as hex, CoLa B as four big-endian bytes).
template <class Reader, class T>
bool read_bits32(Reader& r, T* v) {
  static_assert(sizeof(T) == 4, "32-bit fields only");
  uint32_t u = 0;
  if (!r.u32(&u)) return false;
  std::memcpy(v, &u, 4);
  return true;
}

class BinReader {
 public:
  BinReader(const uint8_t* p, size_t n) : p_(p), n_(n) {}
  bool word(char* out, size_t cap) {  // up to and including the next space
    size_t k = 0;
    while (pos_ < n_ && p_[pos_] != ' ') {
      if (k + 1 >= cap) return false;
      out[k++] = static_cast<char>(p_[pos_++]);
    }
    out[k] = '\0';
    if (pos_ >= n_ || k == 0) return false;
    ++pos_;
    return true;
  }
  bool u8(uint8_t* v) {
    if (n_ - pos_ < 1) return false;
    *v = p_[pos_++];
    return true;
  }
  bool u16(uint16_t* v) {
    if (n_ - pos_ < 2) return false;
    *v = static_cast<uint16_t>((p_[pos_] << 8) | p_[pos_ + 1]);
    pos_ += 2;
    return true;
  }
  bool u32(uint32_t* v) {
    if (n_ - pos_ < 4) return false;
    *v = (static_cast<uint32_t>(p_[pos_]) << 24) | (static_cast<uint32_t>(p_[pos_ + 1]) << 16) |
         (static_cast<uint32_t>(p_[pos_ + 2]) << 8) | p_[pos_ + 3];
    pos_ += 4;
    return true;
  }
  bool i32(int32_t* v) { return read_bits32(*this, v); }
  bool f32(float* v) { return read_bits32(*this, v); }
  bool fixed(char* out, size_t len) {  // exactly len bytes; out has len + 1
    if (n_ - pos_ < len) return false;
    for (size_t i = 0; i < len; ++i) out[i] = static_cast<char>(p_[pos_ + i]);
    out[len] = '\0';
    pos_ += len;
    return true;
  }
  bool lenstr(char* out, size_t cap) {  // uint8 length + chars; truncated into out
    uint8_t l = 0;
    if (!u8(&l) || n_ - pos_ < l) return false;
    copy_trunc(out, cap, p_ + pos_, l);
    pos_ += l;
    return true;
  }
  bool value(uint8_t bits, uint16_t* v) {
    if (bits == 16) return u16(v);
    uint8_t b = 0;
    if (!u8(&b)) return false;
    *v = b;
    return true;
  }
  size_t remaining() const { return n_ - pos_; }
  static void copy_trunc(char* out, size_t cap, const uint8_t* s, size_t l) {
    const size_t k = l < cap - 1 ? l : cap - 1;
    for (size_t i = 0; i < k; ++i) out[i] = static_cast<char>(s[i]);
    out[k] = '\0';
  }

 private:
  const uint8_t* p_;
  size_t n_;
  size_t pos_ = 0;
};

class AsciiReader {
 public:
  AsciiReader(const uint8_t* p, size_t n) : p_(p), n_(n) {}
  bool word(char* out, size_t cap) {
    const uint8_t* t = nullptr;
    size_t l = 0;
    if (!token(&t, &l) || l + 1 > cap) return false;
    BinReader::copy_trunc(out, cap, t, l);
    return true;
  }
  bool u8(uint8_t* v) { return unsigned_max(0xFFu, v); }
  bool u16(uint16_t* v) { return unsigned_max(0xFFFFu, v); }
  bool u32(uint32_t* v) { return unsigned_max(0xFFFFFFFFu, v); }
  bool i32(int32_t* v) {
    const uint8_t* t = nullptr;
    size_t l = 0;
    if (!token(&t, &l)) return false;
    if (t[0] == '+' || t[0] == '-') {  // CoLa A signed decimal
      if (l < 2 || l > 11) return false;
      int64_t acc = 0;
      for (size_t i = 1; i < l; ++i) {
        if (t[i] < '0' || t[i] > '9') return false;
        acc = acc * 10 + (t[i] - '0');
      }
      if (t[0] == '-') acc = -acc;
      if (acc < INT32_MIN || acc > INT32_MAX) return false;
      *v = static_cast<int32_t>(acc);
      return true;
    }
    uint32_t u = 0;
    if (!hex(t, l, &u)) return false;
    std::memcpy(v, &u, 4);
    return true;
  }
  bool f32(float* v) { return read_bits32(*this, v); }
  bool fixed(char* out, size_t len) {
    const uint8_t* t = nullptr;
    size_t l = 0;
    if (!token(&t, &l) || l > len) return false;
    BinReader::copy_trunc(out, len + 1, t, l);
    return true;
  }
  bool lenstr(char* out, size_t cap) {  // "<hex length> <chars>" (chars may hold spaces)
    uint32_t l = 0;
    if (!u32(&l)) return false;
    if (l == 0) {
      out[0] = '\0';
      return true;
    }
    if (n_ - pos_ < l) return false;
    BinReader::copy_trunc(out, cap, p_ + pos_, l);
    pos_ += l;
    if (pos_ < n_) {
      if (p_[pos_] != ' ') return false;
      ++pos_;
    }
    return true;
  }
  bool value(uint8_t bits, uint16_t* v) {
    uint32_t u = 0;
    if (!unsigned_max(bits == 16 ? 0xFFFFu : 0xFFu, &u)) return false;
    *v = static_cast<uint16_t>(u);
    return true;
  }
  size_t remaining() const { return n_ - pos_; }

 private:
  bool token(const uint8_t** t, size_t* l) {
    if (pos_ >= n_) return false;
    const size_t b = pos_;
    while (pos_ < n_ && p_[pos_] != ' ') ++pos_;
    *t = p_ + b;
    *l = pos_ - b;
    if (pos_ < n_) ++pos_;  // one separating space
    return *l > 0;
  }
  static bool hex(const uint8_t* t, size_t l, uint32_t* v) {
    if (l == 0 || l > 8) return false;
    uint32_t acc = 0;
    for (size_t i = 0; i < l; ++i) {
      const uint8_t c = t[i];
      uint32_t d = 0;
      if (c >= '0' && c <= '9')
        d = c - '0';
      else if (c >= 'A' && c <= 'F')
        d = c - 'A' + 10;
      else if (c >= 'a' && c <= 'f')
        d = c - 'a' + 10;
      else
        return false;
      acc = (acc << 4) | d;
    }
    *v = acc;
    return true;
  }
  template <typename T>
  bool unsigned_max(uint32_t max, T* v) {
    const uint8_t* t = nullptr;
    size_t l = 0;
    uint32_t u = 0;
    if (!token(&t, &l) || !hex(t, l, &u) || u > max) return false;
    *v = static_cast<T>(u);
    return true;
  }
  const uint8_t* p_;
  size_t n_;
  size_t pos_ = 0;
};

bool starts_with(const char* s, const char* prefix) {
  return std::strncmp(s, prefix, std::strlen(prefix)) == 0;
}

// Body of decode_lmdscandata. Field order and widths (CoLa B bytes; CoLa A: one token each):
//
//   field                         B size  notes
//   command type, command name    text    "sSN LMDscandata " / "sRA LMDscandata "
//   VersionNumber                 2
//   DeviceNumber                  2
//   SerialNumber                  4
//   DeviceStatus                  2x1
//   TelegramCounter               2
//   ScanCounter                   2
//   TimeSinceStartup              4       us
//   TimeOfTransmission            4       us
//   InputStatus                   2x1
//   OutputStatus                  2x1
//   ReservedByteA                 2
//   ScanFrequency                 4       1/100 Hz
//   MeasurementFrequency          4       100 Hz
//   NumberEncoders                2       then per encoder: Position 4, Speed 2
//   NumberChannels16Bit           2       then per channel:
//     Name 5 (text), ScaleFactor 4 (float), ScaleOffset 4 (float), StartAngle 4 (int32,
//     1/10000 deg), AngularStep 2 (1/10000 deg), NumberData 2, Data 2 x NumberData
//   NumberChannels8Bit            2       same layout, Data 1 x NumberData
//   Position flag 2 [X Y Z XRot YRot ZRot 6x4 float, RotationType 1]
//   Name flag 2 [length 1 + chars]
//   Comment flag 2 [length 1 + chars]
//   Time flag 2 [Year 2, Month 1, Day 1, Hour 1, Minute 1, Second 1, Microsecond 4]
//   EventInfo flag 2 [Type 4 chars, EncoderPosition 4, TimeOfEvent 4, AngleOfEvent 4]
template <typename R>
Status decode_body(R& r, const ColaDecodeOptions& opt, LmdScanData* m, hal::ScanFrame* out) {
  char name[32];
  if (!r.word(m->command_type, sizeof(m->command_type)) || !r.word(name, sizeof(name)))
    return Status::kMalformed;
  if (std::strcmp(name, "LMDscandata") != 0 ||
      (std::strcmp(m->command_type, "sSN") != 0 && std::strcmp(m->command_type, "sRA") != 0))
    return Status::kUnsupported;
  bool ok = r.u16(&m->version_number) && r.u16(&m->device_number) && r.u32(&m->serial_number) &&
            r.u8(&m->device_status[0]) && r.u8(&m->device_status[1]) &&
            r.u16(&m->telegram_counter) && r.u16(&m->scan_counter) &&
            r.u32(&m->time_since_startup_us) && r.u32(&m->time_of_transmission_us) &&
            r.u8(&m->input_status[0]) && r.u8(&m->input_status[1]) && r.u8(&m->output_status[0]) &&
            r.u8(&m->output_status[1]) && r.u16(&m->reserved_byte_a) && r.u32(&m->scan_frequency) &&
            r.u32(&m->measurement_frequency) && r.u16(&m->encoder_count);
  if (!ok) return Status::kMalformed;
  if (m->encoder_count > LmdScanData::kMaxEncoders) return Status::kOverflow;
  for (uint16_t i = 0; i < m->encoder_count; ++i) {
    if (!r.u32(&m->encoders[i].position) || !r.u16(&m->encoders[i].speed))
      return Status::kMalformed;
  }
  int dist = -1;  // index into channels16/8 (8-bit offset by kMaxChannels)
  int rssi = -1;
  for (int pass = 0; pass < 2; ++pass) {
    const uint8_t bits = pass == 0 ? 16 : 8;
    uint16_t* count = pass == 0 ? &m->channel16_count : &m->channel8_count;
    ColaChannel* chans = pass == 0 ? m->channels16 : m->channels8;
    if (!r.u16(count)) return Status::kMalformed;
    if (*count > LmdScanData::kMaxChannels) return Status::kOverflow;
    for (uint16_t c = 0; c < *count; ++c) {
      ColaChannel& ch = chans[c];
      ch.bits = bits;
      if (!(r.fixed(ch.name, 5) && r.f32(&ch.scale_factor) && r.f32(&ch.scale_offset) &&
            r.i32(&ch.start_angle) && r.u16(&ch.angular_step) && r.u16(&ch.count)))
        return Status::kMalformed;
      if (ch.count > hal::ScanFrame::kMaxBeams) return Status::kOverflow;
      const int id = pass * static_cast<int>(LmdScanData::kMaxChannels) + c;
      int role = 0;  // 1 dist, 2 rssi
      if (dist < 0 && starts_with(ch.name, "DIST")) {
        dist = id;
        role = 1;
      } else if (rssi < 0 && starts_with(ch.name, "RSSI")) {
        rssi = id;
        role = 2;
      }
      for (uint16_t k = 0; k < ch.count; ++k) {
        uint16_t v = 0;
        if (!r.value(bits, &v)) return Status::kMalformed;
        if (out == nullptr) continue;
        if (role == 1) {
          const double mm = static_cast<double>(v) * ch.scale_factor + ch.scale_offset;
          const bool valid = v != 0 && mm > 0.0;
          out->range_m[k] = valid ? static_cast<float>(mm * 0.001) : 0.0f;
          out->flags[k] = valid ? hal::kBeamValid : 0;
        } else if (role == 2) {
          out->rssi[k] = v;
        }
      }
    }
  }
  if (dist < 0) return Status::kMalformed;
  uint16_t flag = 0;
  if (!r.u16(&flag) || flag > 1) return Status::kMalformed;
  m->has_position = flag == 1;
  if (m->has_position &&
      !(r.f32(&m->position_x) && r.f32(&m->position_y) && r.f32(&m->position_z) &&
        r.f32(&m->rotation_x) && r.f32(&m->rotation_y) && r.f32(&m->rotation_z) &&
        r.u8(&m->rotation_type)))
    return Status::kMalformed;
  if (!r.u16(&flag) || flag > 1) return Status::kMalformed;
  m->has_name = flag == 1;
  if (m->has_name && !r.lenstr(m->device_name, sizeof(m->device_name))) return Status::kMalformed;
  if (!r.u16(&flag) || flag > 1) return Status::kMalformed;
  m->has_comment = flag == 1;
  if (m->has_comment && !r.lenstr(m->comment, sizeof(m->comment))) return Status::kMalformed;
  if (!r.u16(&flag) || flag > 1) return Status::kMalformed;
  m->has_time = flag == 1;
  if (m->has_time && !(r.u16(&m->year) && r.u8(&m->month) && r.u8(&m->day) && r.u8(&m->hour) &&
                       r.u8(&m->minute) && r.u8(&m->second) && r.u32(&m->microsecond)))
    return Status::kMalformed;
  if (!r.u16(&flag) || flag > 1) return Status::kMalformed;
  m->has_event = flag == 1;
  if (m->has_event && !(r.fixed(m->event_type, 4) && r.u32(&m->event_encoder_position) &&
                        r.u32(&m->event_time_us) && r.i32(&m->event_angle)))
    return Status::kMalformed;
  m->trailing_bytes = r.remaining();

  if (out == nullptr) return Status::kOk;
  const ColaChannel& d = dist < static_cast<int>(LmdScanData::kMaxChannels)
                             ? m->channels16[dist]
                             : m->channels8[dist - LmdScanData::kMaxChannels];
  out->beam_count = d.count;
  out->start_angle_rad =
      static_cast<float>((d.start_angle / 10000.0 + opt.angle_offset_deg) * units::kDegToRad);
  out->step_rad = static_cast<float>(d.angular_step / 10000.0 * units::kDegToRad);
  out->scan_frequency_hz = static_cast<float>(m->scan_frequency / 100.0);
  out->scan_counter = m->scan_counter;
  out->telegram_counter = m->telegram_counter;
  out->device_time_raw_us = m->time_since_startup_us;
  out->has_rssi = false;
  if (rssi >= 0) {
    const ColaChannel& s = rssi < static_cast<int>(LmdScanData::kMaxChannels)
                               ? m->channels16[rssi]
                               : m->channels8[rssi - LmdScanData::kMaxChannels];
    out->has_rssi = s.count == d.count;
  }
  for (uint16_t k = 0; k < d.count; ++k) {
    if (!out->has_rssi) {
      out->rssi[k] = 0;
    } else if (opt.rssi_reflective_threshold > 0 && (out->flags[k] & hal::kBeamValid) &&
               out->rssi[k] >= opt.rssi_reflective_threshold) {
      out->flags[k] |= hal::kBeamReflective;
    }
  }
  return Status::kOk;
}

}  // namespace

Status cola_first_param(ColaVariant v, const ColaMessage& m, uint32_t* value) {
  if (value == nullptr) return Status::kInvalidArgument;
  if (v == ColaVariant::kB) {
    BinReader r(m.params, m.params_len);
    if (m.params_len >= 2 && std::strcmp(m.type, "sFA") == 0) {
      uint16_t e = 0;
      if (!r.u16(&e)) return Status::kMalformed;
      *value = e;
      return Status::kOk;
    }
    uint8_t b = 0;
    if (!r.u8(&b)) return Status::kMalformed;
    *value = b;
    return Status::kOk;
  }
  AsciiReader r(m.params, m.params_len);
  return r.u32(value) ? Status::kOk : Status::kMalformed;
}

Status decode_lmdscandata(ColaVariant v, const uint8_t* payload, size_t len,
                          const ColaDecodeOptions& opt, LmdScanData* meta, hal::ScanFrame* out) {
  if (payload == nullptr || meta == nullptr) return Status::kInvalidArgument;
  *meta = LmdScanData{};
  if (v == ColaVariant::kB) {
    BinReader r(payload, len);
    return decode_body(r, opt, meta, out);
  }
  AsciiReader r(payload, len);
  return decode_body(r, opt, meta, out);
}

}  // namespace poleslam::drivers::sick
