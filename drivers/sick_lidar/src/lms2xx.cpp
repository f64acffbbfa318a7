#include "sick_lidar/lms2xx.hpp"

#include <cmath>
#include <cstring>

#include "units/angle.hpp"

namespace poleslam::drivers::sick {

using hal::Status;

uint16_t lms2xx_crc16(const uint8_t* data, size_t len) {
  uint16_t crc = 0;
  uint8_t prev = 0;
  for (size_t i = 0; i < len; ++i) {
    if (crc & 0x8000u) {
      crc = static_cast<uint16_t>((crc & 0x7FFFu) << 1);
      crc = static_cast<uint16_t>(crc ^ 0x8005u);
    } else {
      crc = static_cast<uint16_t>(crc << 1);
    }
    crc = static_cast<uint16_t>(crc ^ (static_cast<uint16_t>(data[i]) | (prev << 8)));
    prev = data[i];
  }
  return crc;
}

Status lms2xx_baud_mode(uint32_t baud, uint8_t* mode) {
  switch (baud) {
    case 9600:
      *mode = kLmsModeBaud9600;
      return Status::kOk;
    case 19200:
      *mode = kLmsModeBaud19200;
      return Status::kOk;
    case 38400:
      *mode = kLmsModeBaud38400;
      return Status::kOk;
    case 500000:
      *mode = kLmsModeBaud500000;
      return Status::kOk;
    default:
      return Status::kInvalidArgument;
  }
}

namespace {
size_t encode_any(uint8_t address, uint8_t command, const uint8_t* data, size_t data_len,
                  const uint8_t* status, uint8_t* out, size_t cap) {
  if (data_len > 1024) return 0;
  const size_t len_field = 1 + data_len + (status ? 1 : 0);
  const size_t total = 4 + len_field + 2;
  if (cap < total || (data_len > 0 && data == nullptr)) return 0;
  out[0] = kLmsStx;
  out[1] = address;
  out[2] = static_cast<uint8_t>(len_field & 0xFF);
  out[3] = static_cast<uint8_t>(len_field >> 8);
  out[4] = command;
  if (data_len > 0) std::memcpy(out + 5, data, data_len);
  if (status) out[5 + data_len] = *status;
  const uint16_t crc = lms2xx_crc16(out, 4 + len_field);
  out[4 + len_field] = static_cast<uint8_t>(crc & 0xFF);
  out[5 + len_field] = static_cast<uint8_t>(crc >> 8);
  return total;
}
}  // namespace

size_t encode_lms2xx(uint8_t address, uint8_t command, const uint8_t* data, size_t data_len,
                     uint8_t* out, size_t cap) {
  return encode_any(address, command, data, data_len, nullptr, out, cap);
}

size_t encode_lms2xx_reply(uint8_t address, uint8_t command, const uint8_t* data, size_t data_len,
                           uint8_t status, uint8_t* out, size_t cap) {
  return encode_any(address, command, data, data_len, &status, out, cap);
}

size_t encode_lms2xx_status_request(uint8_t* out, size_t cap) {
  return encode_lms2xx(0x00, kLmsCmdStatusRequest, nullptr, 0, out, cap);
}

size_t encode_lms2xx_mode(uint8_t mode, uint8_t* out, size_t cap) {
  return encode_lms2xx(0x00, kLmsCmdModeSelect, &mode, 1, out, cap);
}

size_t encode_lms2xx_request_scan(uint8_t* out, size_t cap) {
  const uint8_t all = 0x01;
  return encode_lms2xx(0x00, kLmsCmdRequestValues, &all, 1, out, cap);
}

FrameEvent Lms2xxFramer::feed(const uint8_t** data, size_t* len) {
  return feed_in_place(buf_, sizeof(buf_), data, len, [this] { return scan(); });
}

FrameEvent Lms2xxFramer::scan() {
  while (start_ < end_) {
    const uint8_t b = buf_[start_];
    if (b != kLmsStx) {
      ++start_;
      if (replies_ && b == kLmsAck) return FrameEvent::kAck;
      if (replies_ && b == kLmsNak) return FrameEvent::kNak;
      ++stats_.bytes_discarded;
      continue;
    }
    const size_t avail = end_ - start_;
    if (avail < 2) return FrameEvent::kNeedMore;
    const bool addr_reply = (buf_[start_ + 1] & kLmsReplyBit) != 0;
    if (addr_reply != replies_) {
      ++start_;
      ++stats_.bytes_discarded;
      continue;
    }
    if (avail < 5) return FrameEvent::kNeedMore;
    const size_t len_field =
        static_cast<size_t>(buf_[start_ + 2]) | (static_cast<size_t>(buf_[start_ + 3]) << 8);
    const size_t total = 4 + len_field + 2;
    const bool cmd_reply = (buf_[start_ + 4] & kLmsReplyBit) != 0;
    const size_t min_len = replies_ ? 2 : 1;  // CMD (+ STATUS)
    if (len_field < min_len || total > kMaxTelegram || cmd_reply != replies_) {
      if (total > kMaxTelegram) ++stats_.oversize;
      ++start_;
      ++stats_.bytes_discarded;
      continue;
    }
    if (avail < total) return FrameEvent::kNeedMore;
    const uint16_t want = lms2xx_crc16(buf_ + start_, 4 + len_field);
    const uint16_t got =
        static_cast<uint16_t>(buf_[start_ + 4 + len_field] | (buf_[start_ + 5 + len_field] << 8));
    if (want != got) return reject_first_byte();
    return deliver(start_, total, total);
  }
  return drained();
}

Status parse_lms2xx(TelegramView t, bool is_reply, Lms2xxTelegram* out) {
  if (t.data == nullptr || t.size < 7 || t.data[0] != kLmsStx) return Status::kMalformed;
  const size_t len_field = static_cast<size_t>(t.data[2]) | (static_cast<size_t>(t.data[3]) << 8);
  if (t.size != 4 + len_field + 2 || len_field < (is_reply ? 2u : 1u)) return Status::kMalformed;
  const uint16_t got = static_cast<uint16_t>(t.data[4 + len_field] | (t.data[5 + len_field] << 8));
  if (lms2xx_crc16(t.data, 4 + len_field) != got) return Status::kBadChecksum;
  out->address = t.data[1];
  out->command = t.data[4];
  out->data = t.data + 5;
  out->data_len = len_field - 1 - (is_reply ? 1 : 0);
  out->has_status = is_reply;
  out->status = is_reply ? t.data[4 + len_field - 1] : 0;
  return Status::kOk;
}

Status decode_lms2xx_scan(const uint8_t* data, size_t len, const Lms2xxDecodeOptions& opt,
                          hal::ScanFrame* out) {
  if (data == nullptr || out == nullptr || len < 2) return Status::kMalformed;
  const uint16_t header = static_cast<uint16_t>(data[0] | (data[1] << 8));
  const uint32_t count = header & 0x03FFu;
  const uint32_t partial_index = (header >> 11) & 0x3u;
  const uint32_t unit = (header >> 14) & 0x3u;
  if (unit > 1) return Status::kMalformed;
  if (count == 0 || len < 2 + 2 * static_cast<size_t>(count)) return Status::kMalformed;
  if (count > hal::ScanFrame::kMaxBeams) return Status::kOverflow;

  float field_deg = opt.field_deg;
  if (field_deg <= 0.0f) {
    switch (count) {
      case 101:
      case 201:
      case 401:
        field_deg = 100.0f;
        break;
      default:
        field_deg = 180.0f;
        break;
    }
  }
  const float step_deg = count > 1 ? field_deg / static_cast<float>(count - 1) : 0.0f;
  // SICK 0 deg is the scanner's right; the middle beam looks forward (x).
  const float start_deg = -0.5f * field_deg + 0.25f * static_cast<float>(partial_index);
  out->start_angle_rad = start_deg * units::kDegToRadF;
  out->step_rad = step_deg * units::kDegToRadF;
  out->beam_count = static_cast<uint16_t>(count);
  out->has_rssi = opt.upper_bits == Lms2xxUpperBits::kReflectorLevels;
  const float unit_m = unit == 0 ? 0.01f : 0.001f;

  for (uint32_t i = 0; i < count; ++i) {
    const uint16_t v = static_cast<uint16_t>(data[2 + 2 * i] | (data[3 + 2 * i] << 8));
    const uint16_t dist = v & 0x1FFFu;
    const uint8_t upper = static_cast<uint8_t>(v >> 13);
    uint8_t flags = 0;
    if (dist == 0x1FFFu || dist == 0x1FF7u) {
      flags = hal::kBeamOverRange;
    } else if (dist == 0x1FFEu) {
      flags = hal::kBeamDazzled;
    } else if (dist >= 0x1FF7u || dist == 0) {
      flags = hal::kBeamInvalid;
    } else {
      flags = hal::kBeamValid;
    }
    switch (opt.upper_bits) {
      case Lms2xxUpperBits::kIgnore:
        break;
      case Lms2xxUpperBits::kFieldsDazzle:
        if (upper & 0x4u) flags |= hal::kBeamDazzled;
        break;
      case Lms2xxUpperBits::kReflectorBit:
        if ((upper & 0x1u) && (flags & hal::kBeamValid)) flags |= hal::kBeamReflective;
        break;
      case Lms2xxUpperBits::kReflectorLevels:
        if (upper >= opt.reflector_min_level && opt.reflector_min_level > 0 &&
            (flags & hal::kBeamValid))
          flags |= hal::kBeamReflective;
        break;
    }
    out->flags[i] = flags;
    out->range_m[i] = (flags & hal::kBeamValid) ? static_cast<float>(dist) * unit_m : 0.0f;
    out->rssi[i] = upper;
  }
  return Status::kOk;
}

Status decode_lms2xx_status(const uint8_t* data, size_t len, Lms2xxStatus* out) {
  if (data == nullptr || out == nullptr || len < 9) return Status::kMalformed;
  for (size_t i = 0; i < 7; ++i) {
    const uint8_t c = data[i];
    out->software_version[i] = (c >= 0x20 && c < 0x7F) ? static_cast<char>(c) : '?';
  }
  out->software_version[7] = '\0';
  out->operating_mode = data[7];
  out->status = data[8];
  return Status::kOk;
}

}  // namespace poleslam::drivers::sick
