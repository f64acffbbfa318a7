// ReplayCanBus: a parsed log as a hal::CanBus with the log's clock.
#include <doctest/doctest.h>

#include <string>
#include <vector>

#include "can_log/replay_can_bus.hpp"

using poleslam::hal::CanBusState;
using poleslam::hal::CanFrame;
using poleslam::hal::Status;
namespace cl = poleslam::drivers::can_log;

TEST_CASE("replay delivers frames in order, follows their time, tracks bus state, then ends") {
  const std::string text =
      "(10.000000) can0 080#01\n"
      "(10.000100) can1 181#AA\n"
      "(10.000200) can0 181#00010000\n"
      "(10.000300) can0 20000040#0000000000000000\n"
      "(10.000400) can0 20000100#0000000000000000\n"
      "(10.000500) can0 20000004#0010000000000000\n";
  std::vector<cl::CandumpRecord> recs;
  REQUIRE(cl::parse_candump_text(text, &recs, nullptr) == Status::kOk);
  cl::ReplayCanBus bus(recs, "can0", 2);
  CanFrame f;
  CHECK(bus.remaining() == 6);
  REQUIRE(bus.receive(&f, 0) == Status::kOk);
  CHECK(f.raw_id() == 0x080);
  CHECK(bus.clock().now_us() == 10000000u);
  REQUIRE(bus.receive(&f, 0) == Status::kOk);  // can1 line skipped
  CHECK(f.raw_id() == 0x181);
  CHECK(f.dlc == 4);
  CHECK(bus.clock().now_us() == 10000200u);
  CHECK(bus.state() == CanBusState::kErrorActive);
  REQUIRE(bus.receive(&f, 0) == Status::kOk);
  CHECK(f.is_error());
  CHECK(bus.state() == CanBusState::kBusOff);
  CHECK(bus.stats().bus_off_events == 1);
  CanFrame out;
  out.id = 0x080;
  CHECK(bus.send(out, 0) == Status::kBusOff);
  REQUIRE(bus.receive(&f, 0) == Status::kOk);  // restarted
  CHECK(bus.state() == CanBusState::kErrorActive);
  REQUIRE(bus.receive(&f, 0) == Status::kOk);  // controller: RX passive
  CHECK(bus.state() == CanBusState::kErrorPassive);
  CHECK(bus.receive(&f, 0) == Status::kDisconnected);
  CHECK(bus.stats().rx_frames == 5);
  CHECK(bus.stats().rx_errors == 3);
  CHECK(bus.send(out, 0) == Status::kOk);
  CHECK(bus.send(out, 0) == Status::kOk);
  CHECK(bus.send(out, 0) == Status::kOverflow);  // max_sent = 2
  CHECK(bus.sent().size() == 2);
  CHECK(bus.receive(nullptr, 0) == Status::kInvalidArgument);
  bus.rewind();
  CHECK(bus.remaining() == 6);
  CHECK(bus.sent().empty());
  cl::ReplayCanBus all(recs);  // no iface filter
  int n = 0;
  while (all.receive(&f, 0) == Status::kOk) ++n;
  CHECK(n == 6);
}
