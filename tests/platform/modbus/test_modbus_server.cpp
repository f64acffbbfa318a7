// The pose server over real loopback TCP: a libmodbus client for every register, word order and
// command register, and a raw socket for malformed traffic. Each case starts its own server on a
// kernel-chosen port of 127.0.0.1; every wait is bounded.
#include <doctest/doctest.h>
#include <modbus/modbus.h>

#include <atomic>
#include <cerrno>
#include <cmath>
#include <memory>
#include <thread>
#include <vector>

#include "modbus_test_util.hpp"

namespace pm = poleslam::platform::modbus;
using poleslam::hal::Status;
using namespace poleslam::test::modbus;

namespace {

struct ModbusDeleter {
  void operator()(modbus_t* ctx) const {
    modbus_close(ctx);
    modbus_free(ctx);
  }
};
using Client = std::unique_ptr<modbus_t, ModbusDeleter>;

Client connect_client(uint16_t port) {
  Client c(modbus_new_tcp("127.0.0.1", port));
  REQUIRE(c != nullptr);
  REQUIRE(modbus_set_response_timeout(c.get(), 2, 0) == 0);
  REQUIRE(modbus_connect(c.get()) == 0);
  return c;
}

std::vector<uint16_t> read_ir(modbus_t* c, int addr = 0, int n = pm::ir::kCount) {
  std::vector<uint16_t> r(static_cast<size_t>(n));
  REQUIRE(modbus_read_input_registers(c, addr, n, r.data()) == n);
  return r;
}

pm::PoseSnapshot sample_pose() {
  pm::PoseSnapshot s;
  s.stamp_us = 987'654'321ull;
  s.x_m = 10.125;
  s.y_m = -4.5;
  s.theta_rad = 2.75;
  s.var_x_m2 = 0.0025;
  s.var_y_m2 = 0.0036;
  s.var_theta_rad2 = 0.0001;
  s.neff = 412.0;
  s.landmark_count = 14;
  s.mode = pm::FilterMode::kSlam;
  s.status_bits = pm::status_bits::kPoseValid | pm::status_bits::kFilterOk |
                  pm::status_bits::kEncodersOk | pm::status_bits::kScannerOk;
  s.cmd_done_seq = 3;
  s.cmd_result = pm::CommandResult::kOk;
  return s;
}

struct Running {
  pm::PoseServer server;
  explicit Running(pm::ServerConfig cfg = local_config()) {
    std::string err;
    REQUIRE_MESSAGE(server.start(cfg, &err) == Status::kOk, err);
    REQUIRE(server.port() != 0);
  }
};

}  // namespace

TEST_CASE("before any publish: test pattern is there, status says never published") {
  Running r;
  Client c = connect_client(r.server.port());
  const auto regs = read_ir(c.get());
  CHECK(regs[0] == 0x47F1);
  CHECK(regs[1] == 0x2000);
  CHECK(regs[2] == 0x0001);
  CHECK(regs[3] == 0xE240);
  CHECK(regs[pm::ir::kMapVersion] == 1);
  CHECK(regs[pm::ir::kHeartbeat] == 0);
  CHECK(regs[pm::ir::kStatus] == (pm::status_bits::kNeverPublished | pm::status_bits::kStale));
  CHECK(regs[pm::ir::kMode] == 0);
  CHECK(regs[pm::ir::kClients] == 1);
}

TEST_CASE("every input register carries the published snapshot") {
  Running r;
  Client c = connect_client(r.server.port());
  const pm::PoseSnapshot s = sample_pose();
  r.server.publish(s);
  const auto g = read_ir(c.get());
  const auto o = pm::WordOrder::kABCD;
  CHECK(pm::unpack_f32(&g[pm::ir::kTestPatternF32], o) == 123456.0f);
  CHECK(g[pm::ir::kHeartbeat] == 1);
  CHECK(g[pm::ir::kStatus] == s.status_bits);  // fresh: no server bits
  CHECK(g[pm::ir::kMode] == static_cast<uint16_t>(pm::FilterMode::kSlam));
  CHECK(pm::unpack_f32(&g[pm::ir::kXF32], o) == 10.125f);
  CHECK(pm::unpack_f32(&g[pm::ir::kYF32], o) == -4.5f);
  CHECK(pm::unpack_f32(&g[pm::ir::kThetaF32], o) == 2.75f);
  CHECK(pm::unpack_i32(&g[pm::ir::kXMm], o) == 10125);
  CHECK(pm::unpack_i32(&g[pm::ir::kYMm], o) == -4500);
  CHECK(pm::unpack_i32(&g[pm::ir::kThetaMrad], o) == 2750);
  CHECK(pm::unpack_f32(&g[pm::ir::kVarX], o) == 0.0025f);
  CHECK(pm::unpack_f32(&g[pm::ir::kVarY], o) == 0.0036f);
  CHECK(pm::unpack_f32(&g[pm::ir::kVarTheta], o) == 0.0001f);
  CHECK(pm::unpack_f32(&g[pm::ir::kNeff], o) == 412.0f);
  CHECK(g[pm::ir::kLandmarkCount] == 14);
  CHECK(g[pm::ir::kClients] == 1);
  CHECK(pm::unpack_u32(&g[pm::ir::kStampMs], o) == 987654u);
  CHECK(g[pm::ir::kAgeMs] < 500);
  CHECK(g[pm::ir::kCmdAcceptedSeq] == 0);
  CHECK(g[pm::ir::kCmdDoneSeq] == 3);
  CHECK(g[pm::ir::kCmdResult] == static_cast<uint16_t>(pm::CommandResult::kOk));
  CHECK(g[pm::ir::kClientsDropped] == 0);
  CHECK(g[pm::ir::kExceptions] == 0);
  // Single registers and sub-ranges read the same values.
  const auto one = read_ir(c.get(), pm::ir::kLandmarkCount, 1);
  CHECK(one[0] == 14);
  const auto last = read_ir(c.get(), pm::ir::kCount - 1, 1);
  CHECK(last[0] == g[pm::ir::kCount - 1]);
  // Heartbeat counts publishes.
  for (int i = 0; i < 5; ++i) r.server.publish(s);
  CHECK(read_ir(c.get(), pm::ir::kHeartbeat, 1)[0] == 6);
  CHECK(r.server.stats().publishes == 6);
}

TEST_CASE("stale bit and age when the publisher stops") {
  pm::ServerConfig cfg = local_config();
  cfg.stale_after_ms = 40;
  Running r(cfg);
  Client c = connect_client(r.server.port());
  pm::PoseSnapshot s = sample_pose();
  r.server.publish(s);
  CHECK((read_ir(c.get(), pm::ir::kStatus, 1)[0] & pm::status_bits::kStale) == 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(120));
  const auto g = read_ir(c.get());
  CHECK((g[pm::ir::kStatus] & pm::status_bits::kStale) != 0);
  CHECK((g[pm::ir::kStatus] & pm::status_bits::kNeverPublished) == 0);
  CHECK(g[pm::ir::kAgeMs] >= 100);
  r.server.publish(s);
  CHECK((read_ir(c.get(), pm::ir::kStatus, 1)[0] & pm::status_bits::kStale) == 0);
}

TEST_CASE("configured word orders: test pattern raw registers and decoded pose") {
  struct Case {
    pm::WordOrder order;
    uint16_t r0, r1;
  };
  const Case cases[] = {{pm::WordOrder::kABCD, 0x47F1, 0x2000},
                        {pm::WordOrder::kCDAB, 0x2000, 0x47F1},
                        {pm::WordOrder::kBADC, 0xF147, 0x0020},
                        {pm::WordOrder::kDCBA, 0x0020, 0xF147}};
  for (const Case& k : cases) {
    CAPTURE(pm::to_string(k.order));
    pm::ServerConfig cfg = local_config();
    cfg.word_order = k.order;
    Running r(cfg);
    r.server.publish(sample_pose());
    Client c = connect_client(r.server.port());
    const auto g = read_ir(c.get());
    CHECK(g[0] == k.r0);
    CHECK(g[1] == k.r1);
    CHECK(pm::unpack_u32(&g[pm::ir::kTestPatternU32], k.order) == 123456u);
    CHECK(pm::unpack_f32(&g[pm::ir::kXF32], k.order) == 10.125f);
    CHECK(pm::unpack_i32(&g[pm::ir::kYMm], k.order) == -4500);
    if (k.order != pm::WordOrder::kABCD) {
      CHECK(pm::unpack_f32(&g[pm::ir::kXF32], pm::WordOrder::kABCD) != 10.125f);
    }
  }
}

TEST_CASE("a multi-register read is one consistent snapshot while publishing concurrently") {
  Running r;
  Client c = connect_client(r.server.port());
  std::atomic<bool> stop{false};
  std::thread publisher([&] {
    pm::PoseSnapshot s;
    for (int k = 0; !stop.load(); ++k) {
      s.x_m = k;
      s.y_m = k;
      s.theta_rad = -static_cast<double>(k % 3000) / 1000.0;
      s.var_theta_rad2 = k;
      r.server.publish(s);
    }
  });
  int mismatches = 0;
  for (int i = 0; i < 300; ++i) {
    const auto g = read_ir(c.get());
    const float x = pm::unpack_f32(&g[pm::ir::kXF32], pm::WordOrder::kABCD);
    const float y = pm::unpack_f32(&g[pm::ir::kYF32], pm::WordOrder::kABCD);
    const float vt = pm::unpack_f32(&g[pm::ir::kVarTheta], pm::WordOrder::kABCD);
    if (x != y || x != vt) ++mismatches;
  }
  stop.store(true);
  publisher.join();
  CHECK(mismatches == 0);
  CHECK(r.server.stats().publishes > 0);
}

TEST_CASE("out-of-range reads and unsupported tables get exceptions; server keeps serving") {
  Running r;
  Client c = connect_client(r.server.port());
  uint16_t buf[130];
  errno = 0;
  CHECK(modbus_read_input_registers(c.get(), pm::ir::kCount - 1, 2, buf) == -1);
  CHECK(errno == EMBXILADD);
  errno = 0;
  CHECK(modbus_read_input_registers(c.get(), 1000, 1, buf) == -1);
  CHECK(errno == EMBXILADD);
  errno = 0;
  CHECK(modbus_read_registers(c.get(), pm::hr::kCount, 1, buf) == -1);
  CHECK(errno == EMBXILADD);
  uint8_t bits[8];
  errno = 0;
  CHECK(modbus_read_bits(c.get(), 0, 1, bits) == -1);
  CHECK(errno == EMBXILFUN);
  errno = 0;
  CHECK(modbus_read_input_bits(c.get(), 0, 1, bits) == -1);
  CHECK(errno == EMBXILFUN);
  errno = 0;
  CHECK(modbus_write_bit(c.get(), 0, 1) == -1);
  CHECK(errno == EMBXILFUN);
  errno = 0;
  CHECK(modbus_write_register(c.get(), pm::hr::kCount, 1) == -1);
  CHECK(errno == EMBXILADD);
  CHECK(read_ir(c.get(), 0, 2)[0] == 0x47F1);  // same connection still served
  const pm::ServerStats st = r.server.stats();
  CHECK(st.exceptions == 7);
  CHECK(read_ir(c.get(), pm::ir::kExceptions, 1)[0] == 7);
}

TEST_CASE("command register: each valid write queues one command for the estimator") {
  Running r;
  Client c = connect_client(r.server.port());
  pm::Command cmd;
  CHECK_FALSE(r.server.poll_command(&cmd));

  REQUIRE(modbus_write_register(c.get(), pm::hr::kCommand, 1) == 1);
  REQUIRE(r.server.poll_command(&cmd));
  CHECK(cmd.code == pm::CommandCode::kResetFilter);
  CHECK(cmd.seq == 1);
  CHECK_FALSE(r.server.poll_command(&cmd));
  CHECK(read_ir(c.get(), pm::ir::kCmdAcceptedSeq, 1)[0] == 1);

  REQUIRE(modbus_write_register(c.get(), pm::hr::kCommand, 2) == 1);
  REQUIRE(modbus_write_register(c.get(), pm::hr::kCommand, 3) == 1);
  REQUIRE(r.server.poll_command(&cmd));
  CHECK(cmd.code == pm::CommandCode::kSaveMap);
  CHECK(cmd.seq == 2);
  REQUIRE(r.server.poll_command(&cmd));
  CHECK(cmd.code == pm::CommandCode::kLocaliseOnSavedMap);
  CHECK(cmd.seq == 3);
  uint16_t hr0 = 0;
  REQUIRE(modbus_read_registers(c.get(), pm::hr::kCommand, 1, &hr0) == 1);
  CHECK(hr0 == 3);

  // 0 clears the register without queueing anything.
  REQUIRE(modbus_write_register(c.get(), pm::hr::kCommand, 0) == 1);
  CHECK_FALSE(r.server.poll_command(&cmd));

  // Unknown code: illegal data value, nothing queued, register unchanged.
  errno = 0;
  CHECK(modbus_write_register(c.get(), pm::hr::kCommand, 77) == -1);
  CHECK(errno == EMBXILVAL);
  CHECK_FALSE(r.server.poll_command(&cmd));
  REQUIRE(modbus_read_registers(c.get(), pm::hr::kCommand, 1, &hr0) == 1);
  CHECK(hr0 == 0);
  CHECK(r.server.stats().commands_queued == 3);
}

TEST_CASE("reset-at-pose takes its arguments from the same multi-register write") {
  for (pm::WordOrder o : {pm::WordOrder::kABCD, pm::WordOrder::kDCBA}) {
    pm::ServerConfig cfg = local_config();
    cfg.word_order = o;
    Running r(cfg);
    Client c = connect_client(r.server.port());
    uint16_t regs[pm::hr::kCount];
    regs[pm::hr::kCommand] = static_cast<uint16_t>(pm::CommandCode::kResetAtPose);
    pm::pack_f32(1.25f, o, regs + pm::hr::kResetXF32);
    pm::pack_f32(-2.5f, o, regs + pm::hr::kResetYF32);
    pm::pack_f32(0.75f, o, regs + pm::hr::kResetThetaF32);
    REQUIRE(modbus_write_registers(c.get(), 0, pm::hr::kCount, regs) == pm::hr::kCount);
    pm::Command cmd;
    REQUIRE(r.server.poll_command(&cmd));
    CHECK(cmd.code == pm::CommandCode::kResetAtPose);
    CHECK(cmd.reset_x_m == 1.25f);
    CHECK(cmd.reset_y_m == -2.5f);
    CHECK(cmd.reset_theta_rad == 0.75f);
    uint16_t back[pm::hr::kCount] = {};
    REQUIRE(modbus_read_registers(c.get(), 0, pm::hr::kCount, back) == pm::hr::kCount);
    for (int i = 0; i < pm::hr::kCount; ++i) CHECK(back[i] == regs[i]);
    // Write-and-read (0x17): command 2, read back the block.
    uint16_t w = 2;
    uint16_t rd[2] = {};
    REQUIRE(modbus_write_and_read_registers(c.get(), 0, 1, &w, 0, 2, rd) == 2);
    CHECK(rd[0] == 2);
    REQUIRE(r.server.poll_command(&cmd));
    CHECK(cmd.code == pm::CommandCode::kSaveMap);
    CHECK(cmd.seq == 2);
  }
}

TEST_CASE("a full command queue answers server-busy and recovers once drained") {
  Running r;
  Client c = connect_client(r.server.port());
  for (size_t i = 0; i < pm::PoseServer::kCommandQueueCapacity; ++i) {
    REQUIRE(modbus_write_register(c.get(), pm::hr::kCommand, 2) == 1);
  }
  errno = 0;
  CHECK(modbus_write_register(c.get(), pm::hr::kCommand, 1) == -1);
  CHECK(errno == EMBXSBUSY);
  CHECK(r.server.stats().commands_rejected_busy == 1);
  pm::Command cmd;
  size_t n = 0;
  uint16_t last_seq = 0;
  while (r.server.poll_command(&cmd)) {
    ++n;
    CHECK(cmd.seq == last_seq + 1);
    last_seq = cmd.seq;
  }
  CHECK(n == pm::PoseServer::kCommandQueueCapacity);
  REQUIRE(modbus_write_register(c.get(), pm::hr::kCommand, 1) == 1);
  REQUIRE(r.server.poll_command(&cmd));
  CHECK(cmd.code == pm::CommandCode::kResetFilter);
}

TEST_CASE("several clients are served at the same time") {
  Running r;
  r.server.publish(sample_pose());
  std::vector<Client> clients;
  for (int i = 0; i < 8; ++i) clients.push_back(connect_client(r.server.port()));
  CHECK(wait_until([&] { return r.server.stats().clients_connected == 8; }));
  std::atomic<int> failures{0};
  std::vector<std::thread> threads;
  for (auto& cl : clients) {
    threads.emplace_back([&failures, ctx = cl.get()] {
      uint16_t g[pm::ir::kCount];
      for (int i = 0; i < 50; ++i) {
        if (modbus_read_input_registers(ctx, 0, pm::ir::kCount, g) != pm::ir::kCount ||
            pm::unpack_f32(&g[pm::ir::kXF32], pm::WordOrder::kABCD) != 10.125f) {
          failures.fetch_add(1);
        }
      }
    });
  }
  for (auto& t : threads) t.join();
  CHECK(failures.load() == 0);
  CHECK(read_ir(clients[0].get(), pm::ir::kClients, 1)[0] == 8);
  clients.clear();
  CHECK(wait_until([&] { return r.server.stats().clients_connected == 0; }));
  CHECK(r.server.stats().clients_closed == 8);
}

TEST_CASE("raw frames: exceptions echo the transaction id and function code") {
  Running r;
  RawClient raw(r.server.port());
  REQUIRE(raw.connected());
  struct Case {
    std::vector<uint8_t> pdu;
    uint8_t fc, code;
  };
  const Case cases[] = {
      {{0x2B, 0x0E, 0x01, 0x00}, 0x2B, 1},  // read device identification: unsupported
      {{0x01, 0, 0, 0, 1}, 0x01, 1},        // coils: none mapped
      {read_pdu(0x04, 0, 0), 0x04, 3},      // quantity 0
      {read_pdu(0x04, 0, 126), 0x04, 3},    // quantity too large
      {read_pdu(0x04, pm::ir::kCount, 1), 0x04, 2},
      {read_pdu(0x03, 0xFFFF, 2), 0x03, 2},
      {{0x04, 0, 0, 0}, 0x04, 3},                 // truncated PDU
      {{0x10, 0, 0, 0, 2, 3, 0, 1, 0}, 0x10, 3},  // byte count disagrees with quantity
      {{0x06, 0, 0, 0, 99}, 0x06, 3},             // unknown command code
  };
  uint16_t tid = 0x0100;
  for (const Case& k : cases) {
    CAPTURE(static_cast<int>(k.fc));
    REQUIRE(raw.send_bytes(adu(tid, k.pdu, 0x11)));
    const auto rsp = raw.recv_bytes(9);
    REQUIRE(rsp.size() == 9);
    CHECK(rsp[0] == (tid >> 8));
    CHECK(rsp[1] == (tid & 0xFF));
    CHECK(rsp[2] == 0);
    CHECK(rsp[3] == 0);
    CHECK(rsp[4] == 0);
    CHECK(rsp[5] == 3);
    CHECK(rsp[6] == 0x11);  // unit id echoed
    CHECK(rsp[7] == (k.fc | 0x80));
    CHECK(rsp[8] == k.code);
    ++tid;
  }
  // Still serving on the same connection.
  REQUIRE(raw.send_bytes(adu(0x7777, read_pdu(0x04, 0, 2))));
  const auto ok = raw.recv_bytes(13);
  REQUIRE(ok.size() == 13);
  CHECK(ok[7] == 0x04);
  CHECK(ok[8] == 4);
  CHECK(ok[9] == 0x47);
  CHECK(ok[10] == 0xF1);
  CHECK(r.server.stats().exceptions == sizeof(cases) / sizeof(cases[0]));
}

TEST_CASE("raw frames: pipelined and byte-by-byte requests are framed correctly") {
  Running r;
  RawClient raw(r.server.port());
  REQUIRE(raw.connected());
  std::vector<uint8_t> two = adu(1, read_pdu(0x04, 0, 2));
  const std::vector<uint8_t> second = adu(2, read_pdu(0x04, 2, 2));
  two.insert(two.end(), second.begin(), second.end());
  REQUIRE(raw.send_bytes(two));
  const auto rsp = raw.recv_bytes(26);
  REQUIRE(rsp.size() == 26);
  CHECK(rsp[1] == 1);
  CHECK(rsp[9] == 0x47);
  CHECK(rsp[13 + 1] == 2);
  CHECK(rsp[13 + 9] == 0x00);
  CHECK(rsp[13 + 10] == 0x01);  // 123456 = 0x0001E240
  const std::vector<uint8_t> slow = adu(3, read_pdu(0x04, 0, 1));
  for (uint8_t b : slow) {
    REQUIRE(raw.send_bytes({b}));
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  const auto one = raw.recv_bytes(11);
  REQUIRE(one.size() == 11);
  CHECK(one[1] == 3);
  CHECK(one[9] == 0x47);
  CHECK(r.server.stats().requests == 3);
}

TEST_CASE("bad MBAP headers and garbage drop the client, counted; others keep being served") {
  Running r;
  Client good = connect_client(r.server.port());
  {
    RawClient raw(r.server.port());
    REQUIRE(raw.connected());
    REQUIRE(raw.send_bytes({0x00, 0x01, 0x12, 0x34, 0x00, 0x06, 0x01, 0x04, 0, 0, 0, 1}));
    CHECK(raw.closed_by_peer());
  }
  {
    RawClient raw(r.server.port());
    REQUIRE(raw.connected());
    REQUIRE(raw.send_bytes({0x00, 0x01, 0x00, 0x00, 0x00, 0x00, 0x01}));  // length 0
    CHECK(raw.closed_by_peer());
  }
  {
    RawClient raw(r.server.port());
    REQUIRE(raw.connected());
    REQUIRE(raw.send_bytes({0x00, 0x01, 0x00, 0x00, 0x03, 0x00, 0x01}));  // length 768
    CHECK(raw.closed_by_peer());
  }
  {
    RawClient raw(r.server.port());
    REQUIRE(raw.connected());
    REQUIRE(raw.send_bytes({'G', 'E', 'T', ' ', '/', ' ', 'H', 'T', 'T', 'P', '/', '1', '.', '1',
                            '\r', '\n', '\r', '\n'}));
    CHECK(raw.closed_by_peer());
  }
  CHECK(wait_until([&] { return r.server.stats().dropped_bad_header == 4; }));
  CHECK(read_ir(good.get(), 0, 2)[0] == 0x47F1);
  CHECK(read_ir(good.get(), pm::ir::kClientsDropped, 1)[0] == 4);
  Client later = connect_client(r.server.port());
  CHECK(read_ir(later.get(), 0, 2)[1] == 0x2000);
}

TEST_CASE("a client that disconnects mid-request is dropped and counted") {
  Running r;  // default 1 s request timeout: the close, not the timeout, ends this request
  {
    RawClient raw(r.server.port());
    REQUIRE(raw.connected());
    const std::vector<uint8_t> full = adu(9, read_pdu(0x04, 0, 2));
    REQUIRE(raw.send_bytes(std::vector<uint8_t>(full.begin(), full.begin() + 9)));
    REQUIRE(wait_until([&] { return r.server.stats().connections_accepted == 1; }));
    std::this_thread::sleep_for(std::chrono::milliseconds(20));  // let the server buffer it
  }                                                              // closed with 3 bytes missing
  CHECK(wait_until([&] { return r.server.stats().dropped_mid_request == 1; }));
  CHECK(r.server.stats().dropped_timeout == 0);
  CHECK(r.server.stats().requests == 0);
  Client c = connect_client(r.server.port());
  CHECK(read_ir(c.get(), 0, 1)[0] == 0x47F1);
}

TEST_CASE("a client that stalls mid-request is dropped after request_timeout_ms") {
  pm::ServerConfig cfg = local_config();
  cfg.request_timeout_ms = 100;
  Running r(cfg);
  Client other = connect_client(r.server.port());
  {
    RawClient raw(r.server.port());
    REQUIRE(raw.connected());
    REQUIRE(raw.send_bytes({0x00, 0x05, 0x00, 0x00, 0x00, 0x06}));  // header only, then silence
    const int64_t t0 = now_ms();
    // Meanwhile the other client is served normally.
    CHECK(read_ir(other.get(), 0, 1)[0] == 0x47F1);
    CHECK(raw.closed_by_peer(3000));
    CHECK(now_ms() - t0 >= 50);
  }
  CHECK(r.server.stats().dropped_timeout == 1);
  CHECK(read_ir(other.get(), 0, 1)[0] == 0x47F1);
}

TEST_CASE("idle clients are dropped after idle_timeout_ms") {
  pm::ServerConfig cfg = local_config();
  cfg.idle_timeout_ms = 100;
  Running r(cfg);
  RawClient raw(r.server.port());
  REQUIRE(raw.connected());
  REQUIRE(raw.send_bytes(adu(1, read_pdu(0x04, 0, 1))));
  CHECK(raw.recv_bytes(11).size() == 11);
  const int64_t t0 = now_ms();
  CHECK(raw.closed_by_peer(3000));
  CHECK(now_ms() - t0 >= 50);
  const pm::ServerStats st = r.server.stats();
  INFO("closed " << st.clients_closed << " io " << st.dropped_io_error << " mid "
                 << st.dropped_mid_request);
  CHECK(st.dropped_timeout == 1);
}

TEST_CASE("connections beyond max_clients are closed at once and counted") {
  pm::ServerConfig cfg = local_config();
  cfg.max_clients = 2;
  Running r(cfg);
  Client a = connect_client(r.server.port());
  Client b = connect_client(r.server.port());
  REQUIRE(wait_until([&] { return r.server.stats().clients_connected == 2; }));
  RawClient third(r.server.port());
  REQUIRE(third.connected());  // the kernel completes the handshake; the server then closes it
  CHECK(third.closed_by_peer());
  CHECK(r.server.stats().connections_rejected == 1);
  CHECK(read_ir(a.get(), 0, 1)[0] == 0x47F1);
  CHECK(read_ir(b.get(), 0, 1)[0] == 0x47F1);
}

TEST_CASE("start errors: bad config, port in use, double start; stop is idempotent") {
  pm::PoseServer s;
  std::string err;
  pm::ServerConfig cfg = local_config();
  cfg.bind_address = "not-an-ip";
  CHECK(s.start(cfg, &err) == Status::kInvalidArgument);
  CHECK(err.find("not-an-ip") != std::string::npos);
  cfg = local_config();
  cfg.max_clients = 0;
  CHECK(s.start(cfg, &err) == Status::kInvalidArgument);
  cfg = local_config();
  cfg.request_timeout_ms = 0;
  CHECK(s.start(cfg, &err) == Status::kInvalidArgument);
  CHECK_FALSE(s.running());

  Running first;
  cfg = local_config();
  cfg.port = first.server.port();
  err.clear();
  CHECK(s.start(cfg, &err) == Status::kIoError);
  CHECK(err.find("bind") != std::string::npos);
  CHECK_FALSE(s.running());

  cfg.port = 0;
  REQUIRE(s.start(cfg, &err) == Status::kOk);
  CHECK(s.running());
  CHECK(s.start(cfg, &err) == Status::kNotReady);
  s.stop();
  CHECK_FALSE(s.running());
  CHECK(s.port() == 0);
  s.stop();
  REQUIRE(s.start(cfg, &err) == Status::kOk);  // restartable
  Client c = connect_client(s.port());
  CHECK(read_ir(c.get(), 0, 1)[0] == 0x47F1);
  s.stop();
  // The connection was closed by stop(): the next request fails instead of hanging.
  modbus_set_response_timeout(c.get(), 0, 300000);
  uint16_t v = 0;
  CHECK(modbus_read_input_registers(c.get(), 0, 1, &v) == -1);
}

TEST_CASE("publish works before start and after stop (no server thread needed)") {
  pm::PoseServer s;
  s.publish(sample_pose());
  CHECK(s.stats().publishes == 1);
  std::string err;
  REQUIRE(s.start(local_config(), &err) == Status::kOk);
  Client c = connect_client(s.port());
  const auto g = read_ir(c.get());
  CHECK(pm::unpack_f32(&g[pm::ir::kXF32], pm::WordOrder::kABCD) == 10.125f);
  s.stop();
  s.publish(sample_pose());
  CHECK(s.stats().publishes == 2);
}
