#include "can_log/candump.hpp"

#include <cstdio>
#include <cstring>

namespace poleslam::drivers::can_log {

using hal::CanFrame;
using hal::Status;

namespace {

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

Status fail(ParseError* err, size_t pos, const char* what) {
  if (err != nullptr) {
    err->column = pos + 1;
    err->what = what;
  }
  return Status::kMalformed;
}

}  // namespace

Status parse_candump_line(std::string_view line, CandumpRecord* out, ParseError* err) {
  if (out == nullptr) return Status::kInvalidArgument;
  while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.remove_suffix(1);
  const size_t n = line.size();
  size_t i = 0;
  // (seconds.micros)
  if (i >= n || line[i] != '(') return fail(err, i, "expected '(' before the timestamp");
  ++i;
  uint64_t sec = 0;
  size_t digits = 0;
  while (i < n && line[i] >= '0' && line[i] <= '9') {
    if (digits >= 12) return fail(err, i, "timestamp seconds too long");
    sec = sec * 10u + static_cast<uint64_t>(line[i] - '0');
    ++digits;
    ++i;
  }
  if (digits == 0) return fail(err, i, "expected timestamp seconds");
  if (i >= n || line[i] != '.') return fail(err, i, "expected '.' in the timestamp");
  ++i;
  uint64_t usec = 0;
  digits = 0;
  while (i < n && line[i] >= '0' && line[i] <= '9') {
    if (digits >= 6) return fail(err, i, "timestamp needs exactly 6 fractional digits");
    usec = usec * 10u + static_cast<uint64_t>(line[i] - '0');
    ++digits;
    ++i;
  }
  if (digits != 6) return fail(err, i, "timestamp needs exactly 6 fractional digits");
  if (i >= n || line[i] != ')') return fail(err, i, "expected ')' after the timestamp");
  ++i;
  if (i >= n || line[i] != ' ') return fail(err, i, "expected ' ' after the timestamp");
  ++i;
  // interface name
  const size_t iface_start = i;
  while (i < n && line[i] != ' ') {
    const char c = line[i];
    if (c < 0x21 || c > 0x7E) return fail(err, i, "bad character in interface name");
    ++i;
  }
  const size_t iface_len = i - iface_start;
  if (iface_len == 0) return fail(err, i, "expected interface name");
  if (iface_len > CandumpRecord::kMaxIfaceLen)
    return fail(err, iface_start, "interface name too long");
  if (i >= n) return fail(err, i, "expected ' ' and a frame after the interface");
  ++i;  // the space
  // ID#DATA
  const size_t id_start = i;
  uint32_t id = 0;
  while (i < n && line[i] != '#') {
    const int v = hex_value(line[i]);
    if (v < 0) return fail(err, i, "bad hex digit in the CAN id");
    if (i - id_start >= 8) return fail(err, i, "CAN id longer than 8 hex digits");
    id = (id << 4) | static_cast<uint32_t>(v);
    ++i;
  }
  if (i >= n) return fail(err, i, "expected '#' after the CAN id");
  const size_t id_len = i - id_start;
  CanFrame f;
  if (id_len == 3) {
    if (id > 0x7FF) return fail(err, id_start, "standard CAN id above 0x7FF");
    f.id = id;
  } else if (id_len == 8) {
    // can-utils: 8 digits are an extended id unless the error flag is set (error frame).
    if ((id & CanFrame::kErrorFlag) != 0) {
      f.id = id & (CanFrame::kIdMask | CanFrame::kErrorFlag);
      if ((id & ~(CanFrame::kIdMask | CanFrame::kErrorFlag)) != 0)
        return fail(err, id_start, "error frame id with EFF/RTR bits");
    } else {
      if ((id & ~CanFrame::kIdMask) != 0) return fail(err, id_start, "extended id above 29 bits");
      f.id = id | CanFrame::kExtendedFlag;
    }
  } else {
    return fail(err, id_start, "CAN id must have 3 (standard) or 8 (extended) hex digits");
  }
  ++i;                                                       // '#'
  if (i < n && line[i] == '#') return Status::kUnsupported;  // CAN FD "##"
  if (i < n && (line[i] == 'R' || line[i] == 'r')) {
    if (f.is_error()) return fail(err, i, "error frame cannot be a remote request");
    f.id |= CanFrame::kRtrFlag;
    ++i;
    if (i < n && line[i] != ' ') {
      const int v = hex_value(line[i]);
      if (v < 0 || v > 8) return fail(err, i, "RTR length must be one digit 0..8");
      f.dlc = static_cast<uint8_t>(v);
      ++i;
    }
  } else {
    uint8_t len = 0;
    while (i < n && line[i] != ' ') {
      if (line[i] == '.') {  // optional byte separator
        ++i;
        continue;
      }
      if (len >= 8) return fail(err, i, "more than 8 data bytes (CAN FD is not supported)");
      const int hi = hex_value(line[i]);
      if (hi < 0) return fail(err, i, "bad hex digit in data");
      if (i + 1 >= n) return fail(err, i + 1, "odd number of hex digits in data");
      const int lo = hex_value(line[i + 1]);
      if (lo < 0) return fail(err, i + 1, "bad hex digit in data");
      f.data[len++] = static_cast<uint8_t>((hi << 4) | lo);
      i += 2;
    }
    f.dlc = len;
  }
  char direction = 0;
  if (i + 2 == n && line[i] == ' ' && (line[i + 1] == 'R' || line[i + 1] == 'T')) {
    direction = line[i + 1];  // asc2log / newer candump append the direction (Rx / Tx)
    i = n;
  }
  if (i < n) return fail(err, i, "unexpected characters after the frame");
  if (sec > (UINT64_MAX - usec) / 1000000u) return fail(err, 1, "timestamp out of range");
  f.stamp_us = sec * 1000000u + usec;
  out->frame = f;
  out->direction = direction;
  std::memset(out->iface, 0, sizeof(out->iface));
  std::memcpy(out->iface, line.data() + iface_start, iface_len);
  return Status::kOk;
}

size_t format_candump_line(const CandumpRecord& rec, char* buf, size_t cap) {
  if (buf == nullptr || cap == 0) return 0;
  const CanFrame& f = rec.frame;
  const size_t iface_len = strnlen(rec.iface, sizeof(rec.iface));
  if (iface_len == 0 || iface_len > CandumpRecord::kMaxIfaceLen || f.dlc > 8) return 0;
  char idbuf[16];
  if (f.is_error()) {
    std::snprintf(idbuf, sizeof(idbuf), "%08X",
                  static_cast<unsigned>(f.id & (CanFrame::kIdMask | CanFrame::kErrorFlag)));
  } else if ((f.id & CanFrame::kExtendedFlag) != 0) {
    std::snprintf(idbuf, sizeof(idbuf), "%08X", static_cast<unsigned>(f.raw_id()));
  } else {
    if (f.raw_id() > 0x7FF) return 0;
    std::snprintf(idbuf, sizeof(idbuf), "%03X", static_cast<unsigned>(f.raw_id()));
  }
  char data[20] = {};
  if ((f.id & CanFrame::kRtrFlag) != 0 && !f.is_error()) {
    // can-utils writes "R" and appends the length only when it is non-zero.
    if (f.dlc > 0) {
      std::snprintf(data, sizeof(data), "R%u", static_cast<unsigned>(f.dlc));
    } else {
      std::snprintf(data, sizeof(data), "R");
    }
  } else {
    static const char kHex[] = "0123456789ABCDEF";
    for (uint8_t k = 0; k < f.dlc; ++k) {
      data[2 * k] = kHex[f.data[k] >> 4];
      data[2 * k + 1] = kHex[f.data[k] & 0x0F];
    }
  }
  const unsigned long long sec = static_cast<unsigned long long>(f.stamp_us / 1000000u);
  const unsigned long long usec = static_cast<unsigned long long>(f.stamp_us % 1000000u);
  const int w = std::snprintf(buf, cap, "(%010llu.%06llu) %.*s %s#%s\n", sec, usec,
                              static_cast<int>(iface_len), rec.iface, idbuf, data);
  if (w < 0 || static_cast<size_t>(w) >= cap) {
    buf[0] = '\0';
    return 0;
  }
  return static_cast<size_t>(w);
}

Status parse_candump_text(std::string_view text, std::vector<CandumpRecord>* out, ParseError* err) {
  if (out == nullptr) return Status::kInvalidArgument;
  size_t line_no = 0;
  size_t pos = 0;
  while (pos < text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line.empty()) continue;
    CandumpRecord rec;
    ParseError e;
    const Status s = parse_candump_line(line, &rec, &e);
    if (s != Status::kOk) {
      if (err != nullptr) {
        *err = e;
        err->line = line_no;
        if (s == Status::kUnsupported) err->what = "CAN FD frame (classic CAN only)";
      }
      return s;
    }
    out->push_back(rec);
  }
  return Status::kOk;
}

std::string to_candump_line(const CanFrame& frame, std::string_view iface) {
  CandumpRecord rec;
  rec.frame = frame;
  const size_t len =
      iface.size() < CandumpRecord::kMaxIfaceLen ? iface.size() : CandumpRecord::kMaxIfaceLen;
  if (len > 0) std::memcpy(rec.iface, iface.data(), len);
  char buf[kMaxLineLen + 1];
  const size_t n = format_candump_line(rec, buf, sizeof(buf));
  return std::string(buf, n);
}

std::string describe(const ParseError& e) {
  std::string s;
  if (e.line > 0) s += "line " + std::to_string(e.line) + ", ";
  s += "column " + std::to_string(e.column) + ": ";
  s += e.what;
  return s;
}

}  // namespace poleslam::drivers::can_log
