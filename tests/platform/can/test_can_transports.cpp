// SocketCanBus frame I/O over its substitute socket (Unix SOCK_SEQPACKET pair carrying
// struct can_frame), and UdpCanBus on 127.0.0.1. Real sockets, bounded timeouts.
#include <doctest/doctest.h>

#include <arpa/inet.h>
#include <fcntl.h>
#include <linux/can.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cstring>
#include <thread>
#include <vector>

#include "platform/posix_clock.hpp"
#include "platform/socketcan_bus.hpp"
#include "platform/udp_can_bus.hpp"

using poleslam::hal::CanBusState;
using poleslam::hal::CanFrame;
using poleslam::hal::Status;
using poleslam::platform::CanIdFilter;
using poleslam::platform::SocketCanBus;
using poleslam::platform::SocketCanConfig;
using poleslam::platform::UdpCanBus;
using poleslam::platform::UdpCanConfig;
using poleslam::platform::UniqueFd;

namespace {

uint64_t now_us() {
  return poleslam::platform::PosixClock().now_us();
}

struct Pair {
  SocketCanBus a, b;
};

void make_pair(Pair* p, const SocketCanConfig& ca = {}, const SocketCanConfig& cb = {}) {
  int sv[2];
  REQUIRE(::socketpair(AF_UNIX, SOCK_SEQPACKET, 0, sv) == 0);
  REQUIRE(p->a.adopt(UniqueFd(sv[0]), ca) == Status::kOk);
  REQUIRE(p->b.adopt(UniqueFd(sv[1]), cb) == Status::kOk);
}

CanFrame frame(uint32_t id, uint8_t dlc, uint8_t seed) {
  CanFrame f;
  f.id = id;
  f.dlc = dlc;
  for (int i = 0; i < dlc; ++i) f.data[i] = static_cast<uint8_t>(seed + i);
  return f;
}

}  // namespace

TEST_CASE("seqpacket substitute: frames cross intact with monotonic receive stamps") {
  Pair p;
  make_pair(&p);
  CHECK(p.a.state() == CanBusState::kErrorActive);
  const uint64_t before = now_us();
  const CanFrame sent[] = {frame(0x181, 8, 0x10), frame(0x080, 0, 0),
                           frame(0x1ABCDE | CanFrame::kExtendedFlag, 3, 0x77),
                           frame(0x123 | CanFrame::kRtrFlag, 2, 0)};
  for (const CanFrame& f : sent) REQUIRE(p.a.send(f, 10000) == Status::kOk);
  uint64_t last = 0;
  for (const CanFrame& f : sent) {
    CanFrame r;
    REQUIRE(p.b.receive(&r, 100000) == Status::kOk);
    CHECK(r.id == f.id);
    CHECK(r.dlc == f.dlc);
    CHECK(std::memcmp(r.data, f.data, f.dlc) == 0);
    CHECK(r.stamp_us >= before);
    CHECK(r.stamp_us <= now_us());
    CHECK(r.stamp_us >= last);
    last = r.stamp_us;
  }
  CHECK(p.a.stats().tx_frames == 4);
  CHECK(p.b.stats().rx_frames == 4);
  // Linux stamps AF_UNIX datagrams too when SO_TIMESTAMP is on: the realtime -> monotonic
  // conversion path is the one exercised here.
  if (p.b.kernel_timestamps()) CHECK(p.b.kernel_stamped() == 4);
}

TEST_CASE("seqpacket substitute: the wire format is struct can_frame") {
  int sv[2];
  REQUIRE(::socketpair(AF_UNIX, SOCK_SEQPACKET, 0, sv) == 0);
  UniqueFd raw(sv[0]);
  SocketCanBus bus;
  REQUIRE(bus.adopt(UniqueFd(sv[1]), {}) == Status::kOk);
  struct can_frame cf;
  std::memset(&cf, 0, sizeof(cf));
  cf.can_id = 0x182;
  cf.can_dlc = 4;
  cf.data[0] = 0x01;
  cf.data[3] = 0x80;
  REQUIRE(::write(raw.get(), &cf, sizeof(cf)) == static_cast<ssize_t>(sizeof(cf)));
  CanFrame r;
  REQUIRE(bus.receive(&r, 100000) == Status::kOk);
  CHECK(r.id == 0x182);
  CHECK(r.dlc == 4);
  CHECK(r.data[0] == 0x01);
  CHECK(r.data[3] == 0x80);
  // And the other way round.
  REQUIRE(bus.send(frame(0x701, 1, 0x05), 10000) == Status::kOk);
  std::memset(&cf, 0, sizeof(cf));
  REQUIRE(::read(raw.get(), &cf, sizeof(cf)) == static_cast<ssize_t>(sizeof(cf)));
  CHECK(cf.can_id == 0x701);
  CHECK(cf.can_dlc == 1);
  CHECK(cf.data[0] == 0x05);
}

TEST_CASE("seqpacket substitute: bad datagrams are counted and skipped, filters apply") {
  int sv[2];
  REQUIRE(::socketpair(AF_UNIX, SOCK_SEQPACKET, 0, sv) == 0);
  UniqueFd raw(sv[0]);
  SocketCanConfig cfg;
  cfg.filters = {CanIdFilter::standard(0x181), CanIdFilter::standard(0x080)};
  cfg.error_mask = 0x040;  // only bus-off error frames
  SocketCanBus bus;
  REQUIRE(bus.adopt(UniqueFd(sv[1]), cfg) == Status::kOk);
  auto put = [&](const void* p, size_t n) {
    REQUIRE(::write(raw.get(), p, n) == static_cast<ssize_t>(n));
  };
  const uint8_t junk[5] = {1, 2, 3, 4, 5};
  put(junk, sizeof(junk));  // short datagram
  struct can_frame cf;
  std::memset(&cf, 0, sizeof(cf));
  cf.can_id = 0x181;
  cf.can_dlc = 9;  // impossible DLC
  put(&cf, sizeof(cf));
  uint8_t big[40] = {};
  put(big, sizeof(big));  // too long (truncated)
  cf.can_dlc = 2;
  cf.can_id = 0x182;  // filtered
  put(&cf, sizeof(cf));
  cf.can_id = 0x181 | CAN_EFF_FLAG;  // extended 0x181: filtered (EFF in the mask)
  put(&cf, sizeof(cf));
  cf.can_id = CAN_ERR_FLAG | 0x004;  // controller error: not in error_mask
  put(&cf, sizeof(cf));
  cf.can_id = 0x181;
  cf.data[0] = 0xAA;
  put(&cf, sizeof(cf));
  CanFrame r;
  REQUIRE(bus.receive(&r, 200000) == Status::kOk);
  CHECK(r.id == 0x181);
  CHECK(r.data[0] == 0xAA);
  CHECK(bus.stats().rx_errors == 3);
  CHECK(bus.filtered() == 3);
  // bus-off error frame passes and changes the state; send fails fast while bus-off.
  cf.can_id = CAN_ERR_FLAG | 0x040;
  cf.can_dlc = 8;
  put(&cf, sizeof(cf));
  REQUIRE(bus.receive(&r, 200000) == Status::kOk);
  CHECK(r.is_error());
  CHECK(bus.state() == CanBusState::kBusOff);
  CHECK(bus.stats().bus_off_events == 1);
  CHECK(bus.send(frame(0x080, 0, 0), 1000) == Status::kBusOff);
  CHECK(bus.stats().tx_errors == 1);
  // a data frame proves the controller is back on the bus
  cf.can_id = 0x080;
  cf.can_dlc = 0;
  put(&cf, sizeof(cf));
  REQUIRE(bus.receive(&r, 200000) == Status::kOk);
  CHECK(bus.state() == CanBusState::kErrorActive);
  CHECK(bus.send(frame(0x080, 0, 0), 1000) == Status::kOk);
}

TEST_CASE("seqpacket substitute: timeout is bounded, peer loss is kDisconnected") {
  Pair p;
  make_pair(&p);
  CanFrame r;
  const uint64_t t0 = now_us();
  CHECK(p.b.receive(&r, 30000) == Status::kTimeout);
  const uint64_t waited = now_us() - t0;
  CHECK(waited >= 30000);
  CHECK(waited < 1000000);
  CHECK(p.b.receive(&r, 0) == Status::kTimeout);
  p.a.close();
  CHECK(p.b.receive(&r, 100000) == Status::kDisconnected);
  CHECK(p.b.send(frame(0x080, 0, 0), 1000) == Status::kDisconnected);
  CHECK(p.a.send(frame(0x080, 0, 0), 1000) == Status::kNotReady);
  CHECK(p.a.receive(&r, 0) == Status::kNotReady);
  CHECK(p.b.receive(nullptr, 0) == Status::kInvalidArgument);
  CanFrame bad = frame(0x080, 0, 0);
  bad.dlc = 9;
  CHECK(p.b.send(bad, 0) == Status::kInvalidArgument);
}

TEST_CASE("seqpacket substitute: a full send queue times out instead of blocking") {
  Pair p;
  make_pair(&p);
  Status s = Status::kOk;
  int sent = 0;
  while (s == Status::kOk && sent < 200000) {
    s = p.a.send(frame(0x181, 8, 1), 2000);
    if (s == Status::kOk) ++sent;
  }
  CHECK(s == Status::kTimeout);
  CHECK(sent > 0);
  CHECK(p.a.stats().tx_errors == 1);
  // draining makes room again
  CanFrame r;
  for (int i = 0; i < 16; ++i) REQUIRE(p.b.receive(&r, 100000) == Status::kOk);
  CHECK(p.a.send(frame(0x181, 8, 1), 100000) == Status::kOk);
}

TEST_CASE("adopt refuses what cannot carry frames") {
  SocketCanBus bus;
  CHECK(bus.adopt(UniqueFd(), {}) == Status::kInvalidArgument);
  int pfd[2];
  REQUIRE(::pipe(pfd) == 0);
  UniqueFd keep(pfd[1]);
  CHECK(bus.adopt(UniqueFd(pfd[0]), {}) == Status::kInvalidArgument);  // not a socket
  int sv[2];
  REQUIRE(::socketpair(AF_UNIX, SOCK_STREAM, 0, sv) == 0);
  UniqueFd keep2(sv[1]);
  CHECK(bus.adopt(UniqueFd(sv[0]), {}) == Status::kInvalidArgument);  // byte stream
  CHECK_FALSE(bus.is_open());
}

TEST_CASE("seqpacket substitute: concurrent sender and receiver threads keep order") {
  Pair p;
  make_pair(&p);
  constexpr int kN = 3000;
  std::atomic<int> send_failures{0};
  std::thread tx([&] {
    for (int i = 0; i < kN; ++i) {
      CanFrame f = frame(0x181, 4, 0);
      std::memcpy(f.data, &i, 4);
      if (p.a.send(f, 500000) != Status::kOk) ++send_failures;
    }
  });
  int got = 0;
  bool in_order = true;
  CanFrame r;
  while (got < kN && p.b.receive(&r, 1000000) == Status::kOk) {
    int v = 0;
    std::memcpy(&v, r.data, 4);
    in_order = in_order && v == got;
    ++got;
  }
  tx.join();
  CHECK(send_failures.load() == 0);
  CHECK(got == kN);
  CHECK(in_order);
}

TEST_CASE("UDP transport on 127.0.0.1: both directions, wire bytes, wrong sizes, strangers") {
  UdpCanBus a, b;
  UdpCanConfig ca;
  ca.peer_port = 9;  // the discard port until b's own port is known
  REQUIRE(a.open(ca) == Status::kOk);
  REQUIRE(a.local_port() != 0);
  UdpCanConfig cb;
  cb.peer_port = a.local_port();
  REQUIRE(b.open(cb) == Status::kOk);
  REQUIRE(a.set_peer("127.0.0.1", b.local_port()) == Status::kOk);

  REQUIRE(a.send(frame(0x181, 8, 3), 10000) == Status::kOk);
  CanFrame r;
  REQUIRE(b.receive(&r, 500000) == Status::kOk);
  CHECK(r.id == 0x181);
  CHECK(r.dlc == 8);
  CHECK(r.data[7] == 10);
  REQUIRE(b.send(frame(0x12345 | CanFrame::kExtendedFlag, 2, 9), 10000) == Status::kOk);
  REQUIRE(a.receive(&r, 500000) == Status::kOk);
  CHECK(r.id == (0x12345u | CanFrame::kExtendedFlag));

  // A hand-made datagram in the documented little-endian layout, from b's own socket.
  const uint8_t wire[16] = {0x82, 0x01, 0, 0, 3, 0, 0, 0, 0xDE, 0xAD, 0xBE, 0, 0, 0, 0, 0};
  REQUIRE(::send(b.core().fd(), wire, sizeof(wire), 0) == 16);
  const uint8_t shortd[7] = {1, 2, 3, 4, 5, 6, 7};
  REQUIRE(::send(b.core().fd(), shortd, sizeof(shortd), 0) == 7);
  // A stranger's datagram is not delivered (the socket is connected to its peer).
  UniqueFd stranger(::socket(AF_INET, SOCK_DGRAM, 0));
  REQUIRE(stranger.valid());
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(a.local_port());
  REQUIRE(::inet_pton(AF_INET, "127.0.0.1", &to.sin_addr) == 1);
  REQUIRE(::sendto(stranger.get(), wire, sizeof(wire), 0, reinterpret_cast<sockaddr*>(&to),
                   sizeof(to)) == 16);
  REQUIRE(b.send(frame(0x080, 1, 7), 10000) == Status::kOk);
  REQUIRE(a.receive(&r, 500000) == Status::kOk);
  CHECK(r.id == 0x182);
  CHECK(r.dlc == 3);
  CHECK(r.data[0] == 0xDE);
  CHECK(r.data[2] == 0xBE);
  REQUIRE(a.receive(&r, 500000) == Status::kOk);
  CHECK(r.id == 0x080);  // the short datagram was dropped, the stranger's never arrived
  CHECK(a.stats().rx_errors == 1);
  CHECK(a.receive(&r, 20000) == Status::kTimeout);

  // Peer gone: sends to a closed port do not poison the receive side.
  b.close();
  (void)a.send(frame(0x080, 0, 0), 1000);
  (void)a.send(frame(0x080, 0, 0), 1000);
  CHECK(a.receive(&r, 20000) == Status::kTimeout);

  UdpCanBus c;
  UdpCanConfig bad;
  CHECK(c.open(bad) == Status::kInvalidArgument);  // no peer port
  bad.peer_port = 1;
  bad.bind_address = "not-an-address";
  CHECK(c.open(bad) == Status::kInvalidArgument);
  CHECK(c.set_peer("127.0.0.1", 5) == Status::kNotReady);
}
