// The fakes' own contract: simulated time only moves forward, events come out at their due
// time in order, a poll with nothing due lets exactly its timeout pass.
#include <doctest/doctest.h>

#include "fakes/fake_clock.hpp"
#include "fakes/scripted_can_bus.hpp"
#include "fakes/scripted_devices.hpp"
#include "fakes/scripted_stream.hpp"

using poleslam::hal::Status;
using namespace poleslam::test;

TEST_CASE("FakeClock never goes back") {
  FakeClock c(100);
  c.advance(5);
  CHECK(c.now_us() == 105);
  c.advance_to(50);
  CHECK(c.now_us() == 105);
  c.advance_to(200);
  CHECK(c.now_us() == 200);
}

TEST_CASE("scripted device events: due order, clock advanced to each, timeouts pass in full") {
  FakeClock clock(1000);
  FakeWheelEncoder enc(clock);
  poleslam::hal::WheelIncrement a, b;
  a.left_rad = 1.0;
  b.left_rad = 2.0;
  enc.events.add(5000, b);
  enc.events.add(3000, a);
  enc.events.add_status(5000, Status::kStale);  // same due time: after b
  poleslam::hal::WheelIncrement out;
  CHECK(enc.poll(&out, 1000) == Status::kTimeout);  // nothing due by 2000
  CHECK(clock.now_us() == 2000);
  CHECK(enc.poll(&out, 10000) == Status::kOk);
  CHECK(out.left_rad == 1.0);
  CHECK(clock.now_us() == 3000);
  CHECK(enc.poll(&out, 10000) == Status::kOk);
  CHECK(out.left_rad == 2.0);
  out.left_rad = -1.0;
  CHECK(enc.poll(&out, 0) == Status::kStale);  // due now: a zero timeout still sees it
  CHECK(out.left_rad == -1.0);                 // a failure leaves *out alone
  CHECK(enc.events.pending() == 0);

  FakeRangeScanner scanner(clock);
  poleslam::hal::ScanFrame f{};
  f.beam_count = 3;
  scanner.events.add(clock.now_us() + 100, f);
  scanner.events.add_status(clock.now_us() + 200, Status::kDisconnected);
  poleslam::hal::ScanFrame got{};
  CHECK(scanner.poll(&got, 1000) == Status::kOk);
  CHECK(got.beam_count == 3);
  CHECK(scanner.poll(&got, 1000) == Status::kDisconnected);
  CHECK(scanner.stats().scans_ok == 1);
  CHECK(scanner.stats().reconnects == 1);
}

TEST_CASE("ScriptedCanBus: frames by stamp, on_send plays a device, scripted failures") {
  FakeClock clock(0);
  ScriptedCanBus bus(clock);
  bus.push(tpdo_frame(1, 7, 300));
  bus.push(sync_frame(1, 100));
  bus.on_send = [&](const poleslam::hal::CanFrame& f) {
    if (f.raw_id() == 0x080) bus.push(tpdo_frame(2, 9, clock.now_us() + 50));
  };
  poleslam::hal::CanFrame f;
  REQUIRE(bus.receive(&f, 1000) == Status::kOk);
  CHECK(f.raw_id() == 0x080);
  CHECK(clock.now_us() == 100);
  REQUIRE(bus.send(sync_frame(2, 0), 0) == Status::kOk);  // the device answers at 150
  REQUIRE(bus.receive(&f, 1000) == Status::kOk);
  CHECK(f.raw_id() == 0x182);
  CHECK(clock.now_us() == 150);
  REQUIRE(bus.receive(&f, 1000) == Status::kOk);
  CHECK(f.raw_id() == 0x181);
  CHECK(f.data[0] == 7);
  CHECK(bus.receive(&f, 500) == Status::kTimeout);
  CHECK(clock.now_us() == 800);
  bus.fail_send = Status::kBusOff;
  CHECK(bus.send(sync_frame(3, 0), 0) == Status::kBusOff);
  CHECK(bus.stats().tx_frames == 1);
  CHECK(bus.stats().tx_errors == 1);
  CHECK(bus.stats().rx_frames == 3);
}

TEST_CASE("ScriptedStream: queued bytes in chunks, an empty queue costs the timeout") {
  FakeClock clock(0);
  ScriptedStream s(clock);
  const uint8_t bytes[] = {1, 2, 3, 4, 5};
  s.push(bytes, sizeof bytes);
  s.max_chunk = 2;
  uint8_t buf[8];
  CHECK(s.read(buf, sizeof buf, 1000) == 2);
  CHECK(s.read(buf, sizeof buf, 1000) == 2);
  CHECK(s.read(buf, sizeof buf, 1000) == 1);
  CHECK(buf[0] == 5);
  const uint64_t before = clock.now_us();
  CHECK(s.read(buf, sizeof buf, 1000) == 0);
  CHECK(clock.now_us() == before + 1000);
  s.disconnected = true;
  CHECK(s.read(buf, sizeof buf, 0) == poleslam::hal::read_error_code(Status::kDisconnected));
  CHECK(s.reconnect() == Status::kOk);
  CHECK(s.reconnects == 1);
}
