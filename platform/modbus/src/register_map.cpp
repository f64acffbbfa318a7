// platform/modbus/src/register_map.cpp: encoding and request checks of the pose server's map.
#include "modbus_server/register_map.hpp"

#include <cctype>
#include <cmath>
#include <cstring>

namespace poleslam::platform::modbus {

bool parse_word_order(const char* text, WordOrder* out) {
  if (text == nullptr || out == nullptr) return false;
  char up[5] = {};
  size_t n = 0;
  for (; text[n] != '\0'; ++n) {
    if (n >= 4) return false;
    up[n] = static_cast<char>(std::toupper(static_cast<unsigned char>(text[n])));
  }
  if (n != 4) return false;
  static const char* const kNames[] = {"ABCD", "CDAB", "BADC", "DCBA"};
  for (int i = 0; i < 4; ++i) {
    if (std::strcmp(up, kNames[i]) == 0) {
      *out = static_cast<WordOrder>(i);
      return true;
    }
  }
  return false;
}

const char* to_string(WordOrder order) {
  switch (order) {
    case WordOrder::kABCD:
      return "ABCD";
    case WordOrder::kCDAB:
      return "CDAB";
    case WordOrder::kBADC:
      return "BADC";
    case WordOrder::kDCBA:
      return "DCBA";
  }
  return "?";
}

const char* to_string(CommandCode code) {
  switch (code) {
    case CommandCode::kNone:
      return "none";
    case CommandCode::kResetFilter:
      return "reset_filter";
    case CommandCode::kSaveMap:
      return "save_map";
    case CommandCode::kLocaliseOnSavedMap:
      return "localise_on_saved_map";
    case CommandCode::kResetAtPose:
      return "reset_at_pose";
  }
  return "unknown";
}

namespace {
uint16_t swap_bytes(uint16_t v) {
  return static_cast<uint16_t>((v << 8) | (v >> 8));
}
}  // namespace

void pack_u32(uint32_t value, WordOrder order, uint16_t out[2]) {
  const uint16_t ab = static_cast<uint16_t>(value >> 16);
  const uint16_t cd = static_cast<uint16_t>(value & 0xFFFFu);
  switch (order) {
    case WordOrder::kABCD:
      out[0] = ab;
      out[1] = cd;
      return;
    case WordOrder::kCDAB:
      out[0] = cd;
      out[1] = ab;
      return;
    case WordOrder::kBADC:
      out[0] = swap_bytes(ab);
      out[1] = swap_bytes(cd);
      return;
    case WordOrder::kDCBA:
      out[0] = swap_bytes(cd);
      out[1] = swap_bytes(ab);
      return;
  }
  out[0] = ab;
  out[1] = cd;
}

uint32_t unpack_u32(const uint16_t in[2], WordOrder order) {
  uint16_t ab = in[0], cd = in[1];
  switch (order) {
    case WordOrder::kABCD:
      break;
    case WordOrder::kCDAB:
      ab = in[1];
      cd = in[0];
      break;
    case WordOrder::kBADC:
      ab = swap_bytes(in[0]);
      cd = swap_bytes(in[1]);
      break;
    case WordOrder::kDCBA:
      ab = swap_bytes(in[1]);
      cd = swap_bytes(in[0]);
      break;
  }
  return (static_cast<uint32_t>(ab) << 16) | cd;
}

void pack_f32(float value, WordOrder order, uint16_t out[2]) {
  uint32_t bits = 0;
  static_assert(sizeof(bits) == sizeof(value), "float32 expected");
  std::memcpy(&bits, &value, sizeof(bits));
  pack_u32(bits, order, out);
}

float unpack_f32(const uint16_t in[2], WordOrder order) {
  const uint32_t bits = unpack_u32(in, order);
  float value = 0.0f;
  std::memcpy(&value, &bits, sizeof(value));
  return value;
}

void pack_i32(int32_t value, WordOrder order, uint16_t out[2]) {
  pack_u32(static_cast<uint32_t>(value), order, out);
}

int32_t unpack_i32(const uint16_t in[2], WordOrder order) {
  const uint32_t bits = unpack_u32(in, order);
  int32_t value = 0;
  std::memcpy(&value, &bits, sizeof(value));
  return value;
}

int32_t to_milli_i32(double value) {
  if (!std::isfinite(value)) return kInvalidInt32;
  const double milli = std::nearbyint(value * 1000.0);
  if (milli >= 2147483647.0) return INT32_MAX;
  if (milli <= -2147483647.0) return -INT32_MAX;  // INT32_MIN is reserved for "invalid"
  return static_cast<int32_t>(milli);
}

namespace {
uint16_t saturate_u16(uint64_t v) {
  return v > 0xFFFFu ? 0xFFFFu : static_cast<uint16_t>(v);
}
}  // namespace

void encode_input_registers(const PoseSnapshot& snap, const ServerFields& server, WordOrder order,
                            uint16_t* regs) {
  std::memset(regs, 0, sizeof(uint16_t) * ir::kCount);
  pack_f32(kTestPatternF32, order, regs + ir::kTestPatternF32);
  pack_u32(kTestPatternU32, order, regs + ir::kTestPatternU32);
  regs[ir::kMapVersion] = kRegisterMapVersion;
  regs[ir::kHeartbeat] = server.heartbeat;
  uint16_t status = static_cast<uint16_t>(snap.status_bits & status_bits::kPublisherMask);
  if (server.stale) status |= status_bits::kStale;
  if (server.never_published) status |= status_bits::kNeverPublished;
  regs[ir::kStatus] = status;
  regs[ir::kMode] = static_cast<uint16_t>(snap.mode);
  pack_f32(static_cast<float>(snap.x_m), order, regs + ir::kXF32);
  pack_f32(static_cast<float>(snap.y_m), order, regs + ir::kYF32);
  pack_f32(static_cast<float>(snap.theta_rad), order, regs + ir::kThetaF32);
  pack_i32(to_milli_i32(snap.x_m), order, regs + ir::kXMm);
  pack_i32(to_milli_i32(snap.y_m), order, regs + ir::kYMm);
  pack_i32(to_milli_i32(snap.theta_rad), order, regs + ir::kThetaMrad);
  pack_f32(static_cast<float>(snap.var_x_m2), order, regs + ir::kVarX);
  pack_f32(static_cast<float>(snap.var_y_m2), order, regs + ir::kVarY);
  pack_f32(static_cast<float>(snap.var_theta_rad2), order, regs + ir::kVarTheta);
  pack_f32(static_cast<float>(snap.neff), order, regs + ir::kNeff);
  regs[ir::kLandmarkCount] = saturate_u16(snap.landmark_count);
  regs[ir::kClients] = server.clients;
  pack_u32(static_cast<uint32_t>((snap.stamp_us / 1000u) & 0xFFFFFFFFu), order,
           regs + ir::kStampMs);
  regs[ir::kAgeMs] = server.age_ms;
  regs[ir::kCmdAcceptedSeq] = server.cmd_accepted_seq;
  regs[ir::kCmdDoneSeq] = snap.cmd_done_seq;
  regs[ir::kCmdResult] = static_cast<uint16_t>(snap.cmd_result);
  regs[ir::kClientsDropped] = server.clients_dropped;
  regs[ir::kExceptions] = server.exceptions;
}

namespace {

constexpr uint8_t kFcReadHolding = 0x03;
constexpr uint8_t kFcReadInput = 0x04;
constexpr uint8_t kFcWriteSingle = 0x06;
constexpr uint8_t kFcWriteMultiple = 0x10;
constexpr uint8_t kFcReadWriteMultiple = 0x17;

constexpr uint8_t kExIllegalFunction = 0x01;
constexpr uint8_t kExIllegalAddress = 0x02;
constexpr uint8_t kExIllegalValue = 0x03;

uint16_t be16(const uint8_t* p) {
  return static_cast<uint16_t>((p[0] << 8) | p[1]);
}

bool range_ok(uint32_t addr, uint32_t qty, uint32_t count) {
  return addr + qty <= count;
}

// A write of `qty` registers at `addr` with big-endian values at `values`: if it covers
// hr::kCommand, the value must be a known CommandCode.
void check_command_write(uint16_t addr, uint16_t qty, const uint8_t* values, RequestCheck* out) {
  if (addr > hr::kCommand || static_cast<uint32_t>(addr) + qty <= hr::kCommand) return;
  const uint16_t v = be16(values + 2 * (hr::kCommand - addr));
  if (v > kMaxCommandCode) {
    out->exception = kExIllegalValue;
    return;
  }
  out->writes_command = true;
  out->command_value = v;
}

void set_write(uint16_t addr, uint16_t qty, size_t offset, RequestCheck* out) {
  if (out->exception != 0) return;
  out->write_addr = addr;
  out->write_qty = qty;
  out->write_values_offset = offset;
}

}  // namespace

void apply_write(const RequestCheck& check, const uint8_t* adu, uint16_t* regs) {
  if (check.exception != 0) return;
  for (uint16_t i = 0; i < check.write_qty; ++i) {
    const size_t reg = static_cast<size_t>(check.write_addr) + i;
    if (reg >= hr::kCount) return;  // check_request never allows it; stay in bounds regardless
    regs[reg] = be16(adu + check.write_values_offset + 2u * i);
  }
}

// PDU layouts (Modbus Application Protocol V1.1b3, section 6), big-endian fields:
//   0x03/0x04  fc | start address (2) | quantity 1..125 (2)                           = 5 bytes
//   0x06       fc | register address (2) | register value (2)                         = 5 bytes
//   0x10       fc | start (2) | quantity 1..123 (2) | byte count = 2N (1) | values    = 6 + 2N
//   0x17       fc | read start (2) | read qty 1..125 (2) | write start (2) |
//              write qty 1..121 (2) | byte count = 2N (1) | values                    = 10 + 2N
RequestCheck check_request(const uint8_t* adu, size_t len) {
  RequestCheck out;
  if (len < kMbapHeaderLength + 1) {
    out.exception = kExIllegalValue;
    return out;
  }
  const uint8_t* pdu = adu + kMbapHeaderLength;
  const size_t pdu_len = len - kMbapHeaderLength;
  out.function = pdu[0];
  switch (pdu[0]) {
    case kFcReadHolding:
    case kFcReadInput: {
      if (pdu_len != 5) {
        out.exception = kExIllegalValue;
        return out;
      }
      const uint16_t addr = be16(pdu + 1), qty = be16(pdu + 3);
      if (qty < 1 || qty > 125) {
        out.exception = kExIllegalValue;
      } else if (!range_ok(addr, qty, pdu[0] == kFcReadInput ? ir::kCount : hr::kCount)) {
        out.exception = kExIllegalAddress;
      }
      return out;
    }
    case kFcWriteSingle: {
      if (pdu_len != 5) {
        out.exception = kExIllegalValue;
        return out;
      }
      const uint16_t addr = be16(pdu + 1);
      if (!range_ok(addr, 1, hr::kCount)) {
        out.exception = kExIllegalAddress;
        return out;
      }
      check_command_write(addr, 1, pdu + 3, &out);
      set_write(addr, 1, kMbapHeaderLength + 3, &out);
      return out;
    }
    case kFcWriteMultiple: {
      if (pdu_len < 6) {
        out.exception = kExIllegalValue;
        return out;
      }
      const uint16_t addr = be16(pdu + 1), qty = be16(pdu + 3);
      const uint8_t byte_count = pdu[5];
      if (qty < 1 || qty > 123 || byte_count != 2 * qty || pdu_len != 6u + byte_count) {
        out.exception = kExIllegalValue;
      } else if (!range_ok(addr, qty, hr::kCount)) {
        out.exception = kExIllegalAddress;
      } else {
        check_command_write(addr, qty, pdu + 6, &out);
        set_write(addr, qty, kMbapHeaderLength + 6, &out);
      }
      return out;
    }
    case kFcReadWriteMultiple: {
      if (pdu_len < 10) {
        out.exception = kExIllegalValue;
        return out;
      }
      const uint16_t raddr = be16(pdu + 1), rqty = be16(pdu + 3);
      const uint16_t waddr = be16(pdu + 5), wqty = be16(pdu + 7);
      const uint8_t byte_count = pdu[9];
      if (rqty < 1 || rqty > 125 || wqty < 1 || wqty > 121 || byte_count != 2 * wqty ||
          pdu_len != 10u + byte_count) {
        out.exception = kExIllegalValue;
      } else if (!range_ok(raddr, rqty, hr::kCount) || !range_ok(waddr, wqty, hr::kCount)) {
        out.exception = kExIllegalAddress;
      } else {
        check_command_write(waddr, wqty, pdu + 10, &out);
        set_write(waddr, wqty, kMbapHeaderLength + 10, &out);
      }
      return out;
    }
    default:
      out.exception = kExIllegalFunction;
      return out;
  }
}

// MBAP header (7 bytes): transaction id (2) | protocol id = 0 (2) | length (2) | unit id (1).
// `length` counts the unit id and the PDU, so the ADU is 6 + length bytes; a PDU is 1..253 bytes.
FrameStatus frame_length(const uint8_t* buf, size_t len, size_t* frame_len) {
  if (len < 6) return FrameStatus::kNeedMore;
  const uint16_t protocol = be16(buf + 2);
  const uint16_t length = be16(buf + 4);
  if (protocol != 0 || length < 2 || length > kMaxAduLength - 6) return FrameStatus::kBadHeader;
  const size_t total = 6u + length;
  if (len < total) return FrameStatus::kNeedMore;
  *frame_len = total;
  return FrameStatus::kComplete;
}

}  // namespace poleslam::platform::modbus
