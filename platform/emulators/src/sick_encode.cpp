// Encoders the emulators use to speak as a SICK device (the driver only decodes).
#include <cmath>
#include <cstdio>
#include <cstring>

#include "emulators/sick_emulators.hpp"
#include "units/angle.hpp"

namespace poleslam::emulators {

namespace {

class BinWriter {
 public:
  BinWriter(uint8_t* p, size_t cap) : p_(p), cap_(cap) {}
  void words(const char* type) {
    raw(type);
    raw(" LMDscandata ");
  }
  void u8(uint32_t v) { byte(static_cast<uint8_t>(v)); }
  void u16(uint32_t v) {
    byte(static_cast<uint8_t>(v >> 8));
    byte(static_cast<uint8_t>(v));
  }
  void u32(uint32_t v) {
    for (int s = 24; s >= 0; s -= 8) byte(static_cast<uint8_t>(v >> s));
  }
  void f32(float f) {
    uint32_t u = 0;
    std::memcpy(&u, &f, 4);
    u32(u);
  }
  void name(const char* s) { raw(s); }  // fixed-width channel name
  void lenstr(const char* s) {
    u8(static_cast<uint32_t>(std::strlen(s)));
    raw(s);
  }
  size_t done() const { return ok_ ? n_ : 0; }

 private:
  void raw(const char* s) {
    for (; *s; ++s) byte(static_cast<uint8_t>(*s));
  }
  void byte(uint8_t b) {
    if (n_ >= cap_) {
      ok_ = false;
      return;
    }
    p_[n_++] = b;
  }
  uint8_t* p_;
  size_t cap_;
  size_t n_ = 0;
  bool ok_ = true;
};

class AsciiWriter {
 public:
  AsciiWriter(uint8_t* p, size_t cap) : p_(p), cap_(cap) {}
  void words(const char* type) {
    raw(type);
    raw(" LMDscandata");
  }
  void u8(uint32_t v) { hex(v); }
  void u16(uint32_t v) { hex(v); }
  void u32(uint32_t v) { hex(v); }
  void f32(float f) {
    uint32_t u = 0;
    std::memcpy(&u, &f, 4);
    hex(u);
  }
  void name(const char* s) {
    raw(" ");
    raw(s);
  }
  void lenstr(const char* s) {
    hex(static_cast<uint32_t>(std::strlen(s)));
    raw(" ");
    raw(s);
  }
  size_t done() const { return ok_ ? n_ : 0; }

 private:
  void hex(uint32_t v) {
    char b[12];
    std::snprintf(b, sizeof(b), " %X", v);
    raw(b);
  }
  void raw(const char* s) {
    for (; *s; ++s) {
      if (n_ >= cap_) {
        ok_ = false;
        return;
      }
      p_[n_++] = static_cast<uint8_t>(*s);
    }
  }
  uint8_t* p_;
  size_t cap_;
  size_t n_ = 0;
  bool ok_ = true;
};

template <typename W>
size_t write_lmd(W& w, const char* type, const hal::ScanFrame& f, const LmdCounters& c) {
  w.words(type);
  w.u16(1);            // VersionNumber
  w.u16(1);            // DeviceNumber
  w.u32(0x00C0FFEEu);  // SerialNumber
  w.u8(0);             // DeviceStatus
  w.u8(0);
  w.u16(c.telegram_counter);
  w.u16(c.scan_counter);
  w.u32(c.time_since_startup_us);
  w.u32(c.time_of_transmission_us);
  w.u8(0);  // InputStatus
  w.u8(0);
  w.u8(0);  // OutputStatus
  w.u8(0);
  w.u16(0);  // ReservedByteA
  w.u32(c.scan_frequency);
  w.u32(360);  // MeasurementFrequency (36 kHz)
  w.u16(0);    // NumberEncoders
  const uint16_t count =
      f.beam_count > hal::ScanFrame::kMaxBeams ? hal::ScanFrame::kMaxBeams : f.beam_count;
  const int32_t start =
      static_cast<int32_t>(std::lround((f.start_angle_rad * units::kRadToDeg + 90.0) * 10000.0));
  const uint32_t step = static_cast<uint32_t>(std::lround(f.step_rad * units::kRadToDeg * 10000.0));
  w.u16(f.has_rssi ? 2 : 1);  // NumberChannels16Bit
  for (int ch = 0; ch < (f.has_rssi ? 2 : 1); ++ch) {
    w.name(ch == 0 ? "DIST1" : "RSSI1");
    w.f32(1.0f);
    w.f32(0.0f);
    w.u32(static_cast<uint32_t>(start));
    w.u16(step & 0xFFFFu);
    w.u16(count);
    for (uint16_t i = 0; i < count; ++i) {
      if (ch == 1) {
        w.u16(f.rssi[i]);
        continue;
      }
      uint32_t mm = 0;
      if ((f.flags[i] & hal::kBeamValid) && f.range_m[i] > 0.0f) {
        const long v = std::lround(static_cast<double>(f.range_m[i]) * 1000.0);
        mm = v < 1 ? 1u : (v > 65535 ? 65535u : static_cast<uint32_t>(v));
      }
      w.u16(mm);
    }
  }
  w.u16(0);  // NumberChannels8Bit
  w.u16(0);  // Position
  w.u16(1);  // Name
  w.lenstr("PoleSLAM emulator");
  w.u16(0);  // Comment
  w.u16(0);  // Time
  w.u16(0);  // EventInfo
  return w.done();
}

}  // namespace

size_t encode_lmdscandata_payload(bool ascii, const char* command_type, const hal::ScanFrame& f,
                                  const LmdCounters& c, uint8_t* out, size_t cap) {
  if (ascii) {
    AsciiWriter w(out, cap);
    return write_lmd(w, command_type, f, c);
  }
  BinWriter w(out, cap);
  return write_lmd(w, command_type, f, c);
}

size_t encode_lms2xx_scan_data(const hal::ScanFrame& f, uint8_t* out, size_t cap) {
  const uint16_t count = f.beam_count > 0x3FF ? 0x3FF : f.beam_count;
  const size_t n = 2 + 2 * static_cast<size_t>(count);
  if (cap < n) return 0;
  const uint16_t header = static_cast<uint16_t>(count | (1u << 14));  // unit: mm
  out[0] = static_cast<uint8_t>(header & 0xFF);
  out[1] = static_cast<uint8_t>(header >> 8);
  for (uint16_t i = 0; i < count; ++i) {
    uint16_t v = 0;
    const uint8_t fl = f.flags[i];
    if (fl & hal::kBeamValid) {
      const long mm = std::lround(static_cast<double>(f.range_m[i]) * 1000.0);
      v = static_cast<uint16_t>(mm < 1 ? 1 : (mm > 0x1FF6 ? 0x1FF6 : mm));
      if (fl & hal::kBeamReflective) v = static_cast<uint16_t>(v | 0x2000u);
    } else if (fl & hal::kBeamDazzled) {
      v = 0x1FFE;
    } else if (fl & hal::kBeamOverRange) {
      v = 0x1FFF;
    } else {
      v = 0x1FFD;
    }
    out[2 + 2 * i] = static_cast<uint8_t>(v & 0xFF);
    out[3 + 2 * i] = static_cast<uint8_t>(v >> 8);
  }
  return n;
}

}  // namespace poleslam::emulators
