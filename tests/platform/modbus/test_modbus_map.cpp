// Pure tests of the register map: word orders, encoding, request checks, MBAP framing and the
// lock-free hand-offs. No sockets.
#include <doctest/doctest.h>

#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <thread>
#include <vector>

#include "modbus_server/handoff.hpp"
#include "modbus_server/register_map.hpp"

namespace pm = poleslam::platform::modbus;

namespace {
const pm::WordOrder kOrders[] = {pm::WordOrder::kABCD, pm::WordOrder::kCDAB, pm::WordOrder::kBADC,
                                 pm::WordOrder::kDCBA};

std::vector<uint8_t> frame(const std::vector<uint8_t>& pdu) {
  const uint16_t len = static_cast<uint16_t>(pdu.size() + 1);
  std::vector<uint8_t> out(7 + pdu.size(), 0);
  out[0] = 0x12;
  out[1] = 0x34;
  out[4] = static_cast<uint8_t>(len >> 8);
  out[5] = static_cast<uint8_t>(len & 0xFF);
  out[6] = 0x01;
  for (size_t i = 0; i < pdu.size(); ++i) out[7 + i] = pdu[i];
  return out;
}

pm::RequestCheck check(const std::vector<uint8_t>& pdu) {
  const std::vector<uint8_t> a = frame(pdu);
  return pm::check_request(a.data(), a.size());
}
}  // namespace

TEST_CASE("word orders place bytes A B C D as documented") {
  // 0x47F12000 is 123456.0f: A=0x47 B=0xF1 C=0x20 D=0x00.
  uint16_t r[2];
  pm::pack_f32(123456.0f, pm::WordOrder::kABCD, r);
  CHECK(r[0] == 0x47F1);
  CHECK(r[1] == 0x2000);
  pm::pack_f32(123456.0f, pm::WordOrder::kCDAB, r);
  CHECK(r[0] == 0x2000);
  CHECK(r[1] == 0x47F1);
  pm::pack_f32(123456.0f, pm::WordOrder::kBADC, r);
  CHECK(r[0] == 0xF147);
  CHECK(r[1] == 0x0020);
  pm::pack_f32(123456.0f, pm::WordOrder::kDCBA, r);
  CHECK(r[0] == 0x0020);
  CHECK(r[1] == 0xF147);
  pm::pack_u32(0x01020304u, pm::WordOrder::kDCBA, r);
  CHECK(r[0] == 0x0403);
  CHECK(r[1] == 0x0201);
}

TEST_CASE("pack and unpack round-trip in every order, and orders are distinguishable") {
  const float values[] = {0.0f, -0.0f, 1.5f, -3.14159f, 1e-30f, 3.4e38f, 123456.0f};
  for (pm::WordOrder o : kOrders) {
    for (float v : values) {
      uint16_t r[2];
      pm::pack_f32(v, o, r);
      const float back = pm::unpack_f32(r, o);
      CHECK(std::memcmp(&back, &v, sizeof(v)) == 0);
    }
    uint16_t r[2];
    pm::pack_i32(-123456789, o, r);
    CHECK(pm::unpack_i32(r, o) == -123456789);
    for (pm::WordOrder other : kOrders) {
      if (other == o) continue;
      pm::pack_f32(pm::kTestPatternF32, o, r);
      CHECK(pm::unpack_f32(r, other) != pm::kTestPatternF32);
    }
  }
}

TEST_CASE("parse_word_order accepts the four names only") {
  pm::WordOrder o = pm::WordOrder::kABCD;
  CHECK(pm::parse_word_order("cdab", &o));
  CHECK(o == pm::WordOrder::kCDAB);
  CHECK(pm::parse_word_order("DCBA", &o));
  CHECK(o == pm::WordOrder::kDCBA);
  CHECK_FALSE(pm::parse_word_order("ABC", &o));
  CHECK_FALSE(pm::parse_word_order("ABCDE", &o));
  CHECK_FALSE(pm::parse_word_order("AABB", &o));
  CHECK_FALSE(pm::parse_word_order("", &o));
  CHECK_FALSE(pm::parse_word_order(nullptr, &o));
  CHECK(o == pm::WordOrder::kDCBA);
  for (pm::WordOrder w : kOrders) {
    pm::WordOrder back = pm::WordOrder::kABCD;
    CHECK(pm::parse_word_order(pm::to_string(w), &back));
    CHECK(back == w);
  }
}

TEST_CASE("to_milli_i32 rounds, saturates and flags non-finite values") {
  CHECK(pm::to_milli_i32(1.2344) == 1234);
  CHECK(pm::to_milli_i32(1.2346) == 1235);
  CHECK(pm::to_milli_i32(-12.3456) == -12346);
  CHECK(pm::to_milli_i32(3.14159265) == 3142);
  CHECK(pm::to_milli_i32(1e12) == INT32_MAX);
  CHECK(pm::to_milli_i32(-1e12) == -INT32_MAX);
  CHECK(pm::to_milli_i32(std::nan("")) == pm::kInvalidInt32);
  CHECK(pm::to_milli_i32(std::numeric_limits<double>::infinity()) == pm::kInvalidInt32);
}

TEST_CASE("encode_input_registers fills every field of the map") {
  pm::PoseSnapshot s;
  s.stamp_us = 5'000'123'456ull;  // 5000123 ms -> wraps nothing yet
  s.x_m = 12.5;
  s.y_m = -3.25;
  s.theta_rad = -1.5;
  s.var_x_m2 = 0.01;
  s.var_y_m2 = 0.02;
  s.var_theta_rad2 = 0.0004;
  s.neff = 321.5;
  s.landmark_count = 70000;  // saturates
  s.mode = pm::FilterMode::kLocalisation;
  s.status_bits = 0xFFFF;  // server bits must be masked off
  s.cmd_done_seq = 7;
  s.cmd_result = pm::CommandResult::kFailed;
  pm::ServerFields f;
  f.heartbeat = 0xBEEF;
  f.clients = 3;
  f.age_ms = 12;
  f.cmd_accepted_seq = 9;
  f.clients_dropped = 4;
  f.exceptions = 5;
  for (pm::WordOrder o : kOrders) {
    uint16_t r[pm::ir::kCount];
    pm::encode_input_registers(s, f, o, r);
    CHECK(pm::unpack_f32(r + pm::ir::kTestPatternF32, o) == 123456.0f);
    CHECK(pm::unpack_u32(r + pm::ir::kTestPatternU32, o) == 123456u);
    CHECK(r[pm::ir::kMapVersion] == pm::kRegisterMapVersion);
    CHECK(r[pm::ir::kHeartbeat] == 0xBEEF);
    CHECK(r[pm::ir::kStatus] == pm::status_bits::kPublisherMask);
    CHECK(r[pm::ir::kMode] == 2);
    CHECK(pm::unpack_f32(r + pm::ir::kXF32, o) == 12.5f);
    CHECK(pm::unpack_f32(r + pm::ir::kYF32, o) == -3.25f);
    CHECK(pm::unpack_f32(r + pm::ir::kThetaF32, o) == -1.5f);
    CHECK(pm::unpack_i32(r + pm::ir::kXMm, o) == 12500);
    CHECK(pm::unpack_i32(r + pm::ir::kYMm, o) == -3250);
    CHECK(pm::unpack_i32(r + pm::ir::kThetaMrad, o) == -1500);
    CHECK(pm::unpack_f32(r + pm::ir::kVarX, o) == 0.01f);
    CHECK(pm::unpack_f32(r + pm::ir::kVarY, o) == 0.02f);
    CHECK(pm::unpack_f32(r + pm::ir::kVarTheta, o) == 0.0004f);
    CHECK(pm::unpack_f32(r + pm::ir::kNeff, o) == 321.5f);
    CHECK(r[pm::ir::kLandmarkCount] == 65535);
    CHECK(r[pm::ir::kClients] == 3);
    CHECK(pm::unpack_u32(r + pm::ir::kStampMs, o) == 5000123u);
    CHECK(r[pm::ir::kAgeMs] == 12);
    CHECK(r[pm::ir::kCmdAcceptedSeq] == 9);
    CHECK(r[pm::ir::kCmdDoneSeq] == 7);
    CHECK(r[pm::ir::kCmdResult] == 2);
    CHECK(r[pm::ir::kClientsDropped] == 4);
    CHECK(r[pm::ir::kExceptions] == 5);
  }
  f.stale = true;
  f.never_published = true;
  s.status_bits = pm::status_bits::kPoseValid;
  uint16_t r[pm::ir::kCount];
  pm::encode_input_registers(s, f, pm::WordOrder::kABCD, r);
  CHECK(r[pm::ir::kStatus] ==
        (pm::status_bits::kPoseValid | pm::status_bits::kStale | pm::status_bits::kNeverPublished));
  s.x_m = std::nan("");
  pm::encode_input_registers(s, f, pm::WordOrder::kABCD, r);
  CHECK(pm::unpack_i32(r + pm::ir::kXMm, pm::WordOrder::kABCD) == pm::kInvalidInt32);
  CHECK(std::isnan(pm::unpack_f32(r + pm::ir::kXF32, pm::WordOrder::kABCD)));
}

TEST_CASE("check_request: reads") {
  CHECK(check({0x04, 0, 0, 0, pm::ir::kCount}).exception == 0);
  CHECK(check({0x04, 0, pm::ir::kCount - 1, 0, 1}).exception == 0);
  CHECK(check({0x04, 0, pm::ir::kCount - 1, 0, 2}).exception == 2);
  CHECK(check({0x04, 0xFF, 0xFF, 0, 1}).exception == 2);
  CHECK(check({0x04, 0, 0, 0, 0}).exception == 3);     // quantity 0
  CHECK(check({0x04, 0, 0, 0, 126}).exception == 3);   // quantity > 125 (before the address)
  CHECK(check({0x04, 0, 0, 0}).exception == 3);        // truncated PDU
  CHECK(check({0x04, 0, 0, 0, 1, 0}).exception == 3);  // trailing byte
  CHECK(check({0x03, 0, 0, 0, pm::hr::kCount}).exception == 0);
  CHECK(check({0x03, 0, 0, 0, pm::hr::kCount + 1}).exception == 2);
  CHECK(check({0x04, 0, 0, 0, 1}).function == 0x04);
}

TEST_CASE("check_request: unsupported functions are illegal functions") {
  for (uint8_t fc : {0x01, 0x02, 0x05, 0x07, 0x0F, 0x11, 0x16, 0x2B, 0x00, 0x80, 0xFF}) {
    CAPTURE(fc);
    CHECK(check({fc, 0, 0, 0, 1}).exception == 1);
  }
  CHECK(check({0x2B}).exception == 1);
}

TEST_CASE("check_request: writes and command values") {
  pm::RequestCheck c = check({0x06, 0, pm::hr::kCommand, 0, 1});
  CHECK(c.exception == 0);
  CHECK(c.writes_command);
  CHECK(c.command_value == 1);
  c = check({0x06, 0, pm::hr::kCommand, 0, pm::kMaxCommandCode + 1});
  CHECK(c.exception == 3);
  CHECK_FALSE(c.writes_command);
  c = check({0x06, 0, pm::hr::kResetXF32, 0x12, 0x34});
  CHECK(c.exception == 0);
  CHECK_FALSE(c.writes_command);
  CHECK(check({0x06, 0, pm::hr::kCount, 0, 1}).exception == 2);
  CHECK(check({0x06, 0, 0, 0}).exception == 3);
  // 0x10: three registers from 0: command 4 + reset x.
  c = check({0x10, 0, 0, 0, 3, 6, 0, 4, 0x3F, 0x80, 0, 0});
  CHECK(c.exception == 0);
  CHECK(c.writes_command);
  CHECK(c.command_value == 4);
  CHECK(check({0x10, 0, 0, 0, 3, 6, 0, 9, 0, 0, 0, 0}).exception == 3);  // bad command
  CHECK(check({0x10, 0, 0, 0, 3, 5, 0, 4, 0, 0, 0}).exception == 3);     // byte count != 2N
  CHECK(check({0x10, 0, 0, 0, 3, 6, 0, 4, 0, 0}).exception == 3);        // values missing
  CHECK(check({0x10, 0, 5, 0, 3, 6, 0, 0, 0, 0, 0, 0}).exception == 2);  // past the end
  CHECK(check({0x10, 0, 0, 0, 0, 0}).exception == 3);                    // quantity 0
  c = check({0x10, 0, 1, 0, 2, 4, 0, 9, 0, 9});  // starts after the command register
  CHECK(c.exception == 0);
  CHECK_FALSE(c.writes_command);
  // 0x17: read 2 from 0, write 1 at 0 (command 2).
  c = check({0x17, 0, 0, 0, 2, 0, 0, 0, 1, 2, 0, 2});
  CHECK(c.exception == 0);
  CHECK(c.command_value == 2);
  CHECK(check({0x17, 0, 0, 0, 8, 0, 0, 0, 1, 2, 0, 2}).exception == 2);  // read past the end
  CHECK(check({0x17, 0, 0, 0, 2, 0, 0, 0, 1, 3, 0, 2}).exception == 3);  // byte count
  CHECK(check({0x17, 0, 0, 0, 2}).exception == 3);                       // truncated
}

TEST_CASE("frame_length follows the MBAP length and rejects non-Modbus headers") {
  std::vector<uint8_t> a = frame({0x04, 0, 0, 0, 2});
  size_t len = 0;
  for (size_t n = 0; n < a.size(); ++n) {
    CHECK(pm::frame_length(a.data(), n, &len) == pm::FrameStatus::kNeedMore);
  }
  CHECK(pm::frame_length(a.data(), a.size(), &len) == pm::FrameStatus::kComplete);
  CHECK(len == 12);
  a.push_back(0x99);  // next request's first byte: the frame still ends at 12
  CHECK(pm::frame_length(a.data(), a.size(), &len) == pm::FrameStatus::kComplete);
  CHECK(len == 12);
  std::vector<uint8_t> bad = {0, 1, 0x12, 0x34, 0, 6, 1};  // protocol id != 0
  CHECK(pm::frame_length(bad.data(), bad.size(), &len) == pm::FrameStatus::kBadHeader);
  bad = {0, 1, 0, 0, 0, 1, 1};  // length 1: no function code
  CHECK(pm::frame_length(bad.data(), bad.size(), &len) == pm::FrameStatus::kBadHeader);
  bad = {0, 1, 0, 0, 0x01, 0x00, 1};  // length 256 > 254
  CHECK(pm::frame_length(bad.data(), bad.size(), &len) == pm::FrameStatus::kBadHeader);
  bad = {0, 1, 0, 0, 0, 254};  // the largest legal length
  CHECK(pm::frame_length(bad.data(), bad.size(), &len) == pm::FrameStatus::kNeedMore);
}

TEST_CASE("SpscQueue keeps order, refuses when full and recovers") {
  pm::SpscQueue<int, 4> q;
  int v = 0;
  CHECK_FALSE(q.pop(&v));
  for (int i = 0; i < 4; ++i) CHECK(q.push(i));
  CHECK(q.full());
  CHECK_FALSE(q.push(99));
  for (int i = 0; i < 4; ++i) {
    REQUIRE(q.pop(&v));
    CHECK(v == i);
  }
  CHECK_FALSE(q.pop(&v));
  CHECK(q.push(5));
  REQUIRE(q.pop(&v));
  CHECK(v == 5);
}

TEST_CASE("SpscQueue across threads delivers every item once, in order") {
  pm::SpscQueue<uint32_t, 8> q;
  constexpr uint32_t kN = 20000;
  std::thread producer([&] {
    for (uint32_t i = 0; i < kN;) {
      if (q.push(i)) {
        ++i;
      } else {
        std::this_thread::yield();
      }
    }
  });
  uint32_t expect = 0;
  bool in_order = true;
  while (expect < kN) {
    uint32_t v = 0;
    if (q.pop(&v)) {
      in_order = in_order && v == expect;
      ++expect;
    } else {
      std::this_thread::yield();
    }
  }
  producer.join();
  CHECK(in_order);
}

TEST_CASE("SeqLock readers never see a torn snapshot") {
  struct Wide {
    uint64_t a[9];
  };
  pm::SeqLock<Wide> lock;
  std::atomic<bool> stop{false};
  std::thread writer([&] {
    Wide w{};
    for (uint64_t k = 1; !stop.load(std::memory_order_relaxed); ++k) {
      for (auto& x : w.a) x = k;
      lock.write(w);
    }
  });
  uint64_t torn = 0, reads = 0, last = 0;
  bool monotonic = true;
  for (int i = 0; i < 50000; ++i) {
    Wide w{};
    if (!lock.read(&w)) continue;
    ++reads;
    for (auto x : w.a) torn += x != w.a[0] ? 1 : 0;
    monotonic = monotonic && w.a[0] >= last;
    last = w.a[0];
  }
  stop.store(true);
  writer.join();
  CHECK(reads > 0);
  CHECK(torn == 0);
  CHECK(monotonic);
  CHECK(lock.writes() >= last);
}

TEST_CASE("apply_write applies exactly the checked write range") {
  uint16_t regs[pm::hr::kCount] = {9, 9, 9, 9, 9, 9, 9};
  std::vector<uint8_t> a = frame({0x10, 0, 1, 0, 2, 4, 0x12, 0x34, 0x56, 0x78});
  pm::RequestCheck c = pm::check_request(a.data(), a.size());
  REQUIRE(c.exception == 0);
  CHECK(c.write_addr == 1);
  CHECK(c.write_qty == 2);
  pm::apply_write(c, a.data(), regs);
  CHECK(regs[0] == 9);
  CHECK(regs[1] == 0x1234);
  CHECK(regs[2] == 0x5678);
  CHECK(regs[3] == 9);
  a = frame({0x06, 0, 0, 0, 4});
  c = pm::check_request(a.data(), a.size());
  pm::apply_write(c, a.data(), regs);
  CHECK(regs[0] == 4);
  a = frame({0x17, 0, 0, 0, 1, 0, 6, 0, 1, 2, 0xAB, 0xCD});
  c = pm::check_request(a.data(), a.size());
  pm::apply_write(c, a.data(), regs);
  CHECK(regs[6] == 0xABCD);
  a = frame({0x10, 0, 6, 0, 2, 4, 1, 1, 1, 1});  // past the end: refused, nothing written
  c = pm::check_request(a.data(), a.size());
  CHECK(c.exception == 2);
  CHECK(c.write_qty == 0);
  pm::apply_write(c, a.data(), regs);
  CHECK(regs[6] == 0xABCD);
  a = frame({0x04, 0, 0, 0, 1});
  c = pm::check_request(a.data(), a.size());
  CHECK(c.write_qty == 0);
}
