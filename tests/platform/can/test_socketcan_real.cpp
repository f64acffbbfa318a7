// SocketCanBus on a real AF_CAN socket (vcan0 or can0 on the robot). Reports skipped when the
// kernel has no AF_CAN (this build machine) or no vcan0 interface exists.
//   sudo modprobe vcan && sudo ip link add dev vcan0 type vcan && sudo ip link set up vcan0
#include <doctest/doctest.h>

#include <net/if.h>
#include <sys/socket.h>
#include <unistd.h>

#include <linux/can.h>

#include "platform/posix_clock.hpp"
#include "platform/socketcan_bus.hpp"
#include "test_support.hpp"

using poleslam::hal::CanFrame;
using poleslam::hal::Status;
using poleslam::platform::CanIdFilter;
using poleslam::platform::SocketCanBus;
using poleslam::platform::SocketCanConfig;

TEST_CASE("real SocketCAN: send on one socket, kernel-filtered and stamped receive on another") {
  const int probe = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (probe < 0) {
    poleslam::test::request_skip("kernel has no AF_CAN (socket(PF_CAN) failed)");
    SocketCanBus b;
    SocketCanConfig c;
    c.interface = "vcan0";
    CHECK(b.open(c) == Status::kUnsupported);  // the same failure, as the bus reports it
    return;
  }
  ::close(probe);
  if (::if_nametoindex("vcan0") == 0) {
    poleslam::test::request_skip("no vcan0 interface");
    return;
  }
  SocketCanConfig tx_cfg;
  tx_cfg.interface = "vcan0";
  SocketCanConfig rx_cfg = tx_cfg;
  rx_cfg.filters = {CanIdFilter::standard(0x181)};
  SocketCanBus tx, rx;
  REQUIRE(tx.open(tx_cfg) == Status::kOk);
  REQUIRE(rx.open(rx_cfg) == Status::kOk);
  CHECK(rx.kernel_timestamps());
  CanFrame f;
  f.id = 0x182;
  f.dlc = 1;
  REQUIRE(tx.send(f, 10000) == Status::kOk);
  f.id = 0x181;
  f.dlc = 2;
  f.data[1] = 0x42;
  const uint64_t before = poleslam::platform::PosixClock().now_us();
  REQUIRE(tx.send(f, 10000) == Status::kOk);
  CanFrame r;
  REQUIRE(rx.receive(&r, 200000) == Status::kOk);
  CHECK(r.id == 0x181);
  CHECK(r.data[1] == 0x42);
  CHECK(r.stamp_us + 2000 >= before);
  CHECK(r.stamp_us <= poleslam::platform::PosixClock().now_us());
  CHECK(rx.kernel_stamped() == 1);
  CHECK(rx.filtered() == 0);  // 0x182 was dropped by the kernel filter already
  SocketCanConfig missing;
  missing.interface = "nosuchcan9";
  SocketCanBus m;
  CHECK(m.open(missing) == Status::kInvalidArgument);
}
