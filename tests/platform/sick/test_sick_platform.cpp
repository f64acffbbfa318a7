// The SICK drivers over the real transports (pty, loopback TCP) against the emulators:
// streaming, fault injection, recovery from disconnects within 1 s, counters.
#include <doctest/doctest.h>

#include <fcntl.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <string>
#include <thread>

#include "emulators/scan_source.hpp"
#include "emulators/sick_emulators.hpp"
#include "platform/posix_clock.hpp"
#include "platform/pty.hpp"
#include "platform/serial_stream.hpp"
#include "platform/tcp_stream.hpp"
#include "sick_lidar/scanner.hpp"
#include "test_support.hpp"
#ifdef POLESLAM_HAVE_SIM
#include "emulators/sim_scan_source.hpp"
#endif

using namespace poleslam;
using namespace poleslam::drivers::sick;

namespace {

bool have_pty() {
  platform::PtyPair p;
  return platform::open_pty(&p) == hal::Status::kOk;
}

std::string temp_link(const char* tag) {
  return "/tmp/poleslam_sick_" + std::string(tag) + "_" + std::to_string(::getpid());
}

/// Polls until `n` scans arrived or `budget_ms` passed; waits out back-offs without spinning.
template <typename Scanner>
int collect(Scanner& sc, hal::ScanFrame* f, int n, int budget_ms) {
  platform::PosixClock clk;
  const uint64_t end = clk.now_us() + static_cast<uint64_t>(budget_ms) * 1000;
  int got = 0;
  while (got < n && clk.now_us() < end) {
    const hal::Status st = sc.poll(f, 20000);
    if (st == hal::Status::kOk) ++got;
    if (st == hal::Status::kDisconnected)
      std::this_thread::sleep_for(std::chrono::microseconds(sc.retry_in_us() + 1000));
  }
  return got;
}

/// Time from a fault until the next scan, in ms (or a large value if none came).
template <typename Scanner>
double recovery_ms(Scanner& sc, hal::ScanFrame* f, int budget_ms) {
  platform::PosixClock clk;
  const uint64_t t0 = clk.now_us();
  // Scans already on their way are not proof of recovery: require one sent after the fault.
  while (clk.now_us() - t0 < static_cast<uint64_t>(budget_ms) * 1000) {
    const hal::Status st = sc.poll(f, 20000);
    if (st == hal::Status::kOk && f->host_stamp_us > t0 && sc.stats().reconnects > 0)
      return (clk.now_us() - t0) / 1000.0;
    if (st == hal::Status::kDisconnected)
      std::this_thread::sleep_for(std::chrono::microseconds(sc.retry_in_us() + 500));
  }
  return 1e9;
}

}  // namespace

TEST_CASE("serial stream on a pty: open, speeds, I/O, hangup") {
  if (!have_pty()) {
    test::request_skip("no pseudo-terminals here");
    return;
  }
  platform::PtyPair pty;
  REQUIRE(platform::open_pty(&pty) == hal::Status::kOk);
  platform::SerialStream s(pty.slave_path, 9600);
  REQUIRE(s.open() == hal::Status::kOk);
  for (uint32_t b : {19200u, 38400u, 500000u, 9600u}) {
    CHECK(s.set_baud_rate(b) == hal::Status::kOk);
    CHECK(s.baud() == b);
  }
  CHECK(s.set_baud_rate(115200) == hal::Status::kInvalidArgument);
  const uint8_t msg[] = {0x02, 0x00, 0x0A, 0x0D, 0x03, 0xFF};  // raw: no CR/LF translation
  REQUIRE(s.write(msg, sizeof(msg), 100000) == hal::Status::kOk);
  uint8_t buf[16];
  REQUIRE(platform::poll_readable(pty.master.get(), 500000) == 1);
  CHECK(::read(pty.master.get(), buf, sizeof(buf)) == static_cast<ssize_t>(sizeof(msg)));
  CHECK(std::equal(msg, msg + sizeof(msg), buf));
  CHECK(::write(pty.master.get(), msg, sizeof(msg)) == static_cast<ssize_t>(sizeof(msg)));
  CHECK(s.read(buf, sizeof(buf), 500000) == static_cast<int32_t>(sizeof(msg)));
  CHECK(s.read(buf, sizeof(buf), 10000) == 0);  // nothing more: timeout, not an error
  pty.master.reset();
  pty.slave_hold.reset();
  CHECK(s.read(buf, sizeof(buf), 200000) == hal::read_error_code(hal::Status::kDisconnected));
  CHECK_FALSE(s.is_open());
  platform::SerialStream missing("/nonexistent/tty", 9600);
  CHECK(missing.open() == hal::Status::kDisconnected);
  platform::SerialStream not_tty("/dev/null", 9600);
  CHECK(not_tty.open() == hal::Status::kIoError);
  platform::SerialStream bad_speed(pty.slave_path, 1234);
  CHECK(bad_speed.open() == hal::Status::kInvalidArgument);
}

TEST_CASE("tcp stream: refused, connect, exchange, peer close") {
  platform::TcpStream refused("127.0.0.1", 1, 200000);
  CHECK(refused.connect() == hal::Status::kDisconnected);
  platform::UniqueFd l(::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0));
  REQUIRE(l.valid());
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t al = sizeof(a);
  REQUIRE(::bind(l.get(), reinterpret_cast<sockaddr*>(&a), sizeof(a)) == 0);
  REQUIRE(::listen(l.get(), 1) == 0);
  REQUIRE(::getsockname(l.get(), reinterpret_cast<sockaddr*>(&a), &al) == 0);
  platform::TcpStream t("127.0.0.1", ntohs(a.sin_port), 500000);
  REQUIRE(t.connect() == hal::Status::kOk);
  platform::UniqueFd peer(::accept(l.get(), nullptr, nullptr));
  REQUIRE(peer.valid());
  const uint8_t msg[] = {1, 2, 3, 4};
  REQUIRE(t.write(msg, sizeof(msg), 100000) == hal::Status::kOk);
  uint8_t buf[8];
  CHECK(::recv(peer.get(), buf, sizeof(buf), 0) == 4);
  CHECK(::send(peer.get(), msg, 3, 0) == 3);
  CHECK(t.read(buf, sizeof(buf), 500000) == 3);
  CHECK(t.read(buf, sizeof(buf), 10000) == 0);
  CHECK(t.set_baud_rate(9600) == hal::Status::kUnsupported);
  peer.reset();
  CHECK(t.read(buf, sizeof(buf), 500000) == hal::read_error_code(hal::Status::kDisconnected));
  CHECK(t.write(msg, sizeof(msg), 1000) == hal::Status::kDisconnected);
  CHECK(t.reconnect() == hal::Status::kOk);  // the listener is still there
  platform::TcpStream unresolvable("no.such.host.invalid", 2112, 200000);
  CHECK(unresolvable.connect() == hal::Status::kInvalidArgument);
}

TEST_CASE("LMS2xx driver against the pty emulator: baud change, faults, disconnect") {
  if (!have_pty()) {
    test::request_skip("no pseudo-terminals here");
    return;
  }
  emulators::SyntheticScanSource src;
  emulators::Lms2xxEmulator::Options eo;
  eo.link_path = temp_link("lms");
  eo.scan_period_us = 20000;
  emulators::Lms2xxEmulator emu(src, eo);
  REQUIRE(emu.start() == hal::Status::kOk);
  platform::SerialStream serial(emu.device_path(), 9600);
  REQUIRE(serial.open() == hal::Status::kOk);
  platform::PosixClock clock;
  Lms2xxScannerConfig cfg;
  cfg.target_baud = 38400;
  cfg.timing.reply_timeout_us = 200000;
  cfg.timing.watchdog_us = 300000;
  cfg.timing.backoff_initial_us = 50000;
  Lms2xxScanner sc(serial, clock, cfg);
  static hal::ScanFrame f;
  REQUIRE(collect(sc, &f, 5, 3000) == 5);
  CHECK(emu.stats.baud.load() == 38400);
  CHECK(sc.detail().baud_changes == 1);
  CHECK(serial.baud() == 38400);
  CHECK(f.beam_count == 361);
  int reflective = 0;
  for (int i = 0; i < f.beam_count; ++i) reflective += (f.flags[i] & hal::kBeamReflective) ? 1 : 0;
  CHECK(reflective > 0);
  CHECK((f.flags[10] & hal::kBeamOverRange) != 0);

  SUBCASE("torn, garbage and corrupted telegrams") {
    emu.faults.torn = 3;
    emu.faults.garbage = 3;
    emu.faults.bad_checksum = 2;
    REQUIRE(collect(sc, &f, 8, 3000) == 8);
    CHECK(sc.stats().telegrams_rejected >= 2);
    CHECK(sc.stats().bytes_discarded >= 3);
  }
  SUBCASE("disconnect (pty hangs up): recovered within 1 s") {
    emu.faults.disconnect = true;
    const double ms = recovery_ms(sc, &f, 2000);
    MESSAGE("LMS2xx pty recovery: ", ms, " ms");
    CHECK(ms < 1000.0);
    CHECK(sc.detail().disconnects >= 1);
    CHECK(sc.stats().reconnects >= 1);
    CHECK(emu.stats.disconnects.load() == 1);
    CHECK(sc.detail().line_baud == 38400);  // the device kept its speed; found at once
  }
  SUBCASE("silence trips the watchdog, then the stream resumes") {
    emu.faults.silence_ms = 600;
    const double ms = recovery_ms(sc, &f, 3000);
    CHECK(ms < 1500.0);
    CHECK(sc.stats().watchdog_trips >= 1);
  }
  emu.stop();
}

TEST_CASE("CoLa driver against the TCP emulator, both variants") {
  for (const auto variant : {ColaVariant::kB, ColaVariant::kA}) {
    CAPTURE(static_cast<int>(variant));
    emulators::SyntheticScanSource src;
    emulators::ColaEmulator::Options eo;
    eo.scan_period_us = 20000;
    eo.device_clock_start_us = 0xFFFFFFFFu - 150000u;  // wraps after ~7 scans
    emulators::ColaEmulator emu(src, eo);
    REQUIRE(emu.start() == hal::Status::kOk);
    platform::TcpStream tcp("127.0.0.1", emu.port(), 500000);
    REQUIRE(tcp.connect() == hal::Status::kOk);
    platform::PosixClock clock;
    ColaScannerConfig cfg;
    cfg.variant = variant;
    cfg.login = true;
    cfg.decode.rssi_reflective_threshold = 2000;
    cfg.timing.reply_timeout_us = 300000;
    cfg.timing.watchdog_us = 300000;
    ColaScanner sc(tcp, clock, cfg);
    static hal::ScanFrame f;
    REQUIRE(collect(sc, &f, 12, 3000) == 12);
    CHECK(sc.detail().device_clock_wraps == 1);
    CHECK(f.device_stamp_us > 0xFFFFFFFFull);
    CHECK(f.has_rssi);
    int reflective = 0;
    for (int i = 0; i < f.beam_count; ++i)
      reflective += (f.flags[i] & hal::kBeamReflective) ? 1 : 0;
    CHECK(reflective > 0);
    CHECK(sc.last_header().has_name);

    emu.faults.skip_scans = 3;
    REQUIRE(collect(sc, &f, 3, 2000) == 3);
    CHECK(sc.stats().scans_dropped == 3);

    emu.faults.torn = 4;
    emu.faults.garbage = 2;
    emu.faults.bad_checksum = 2;
    REQUIRE(collect(sc, &f, 8, 3000) == 8);
    CHECK(sc.stats().telegrams_rejected >= 2);
    CHECK(sc.stats().bytes_discarded > 0);

    emu.faults.disconnect = true;
    const double ms = recovery_ms(sc, &f, 2000);
    MESSAGE("CoLa TCP recovery: ", ms, " ms");
    CHECK(ms < 1000.0);
    CHECK(sc.detail().disconnects >= 1);
    CHECK(emu.stats.disconnects.load() == 1);
    CHECK(emu.stats.connections.load() == 2);
    CHECK(emu.stats.bad_commands.load() == 0);
    CHECK(sc.stop() == hal::Status::kOk);
    emu.stop();
  }
}

#ifdef POLESLAM_HAVE_SIM
TEST_CASE("the simulator's raw beams through the CoLa B emulator") {
  sim::Simulator simulator(sim::default_world(), 7);
  emulators::SimScanSource src(simulator);
  emulators::ColaEmulator::Options eo;
  eo.variant = emulators::ColaEmulator::Variant::kB;
  eo.scan_period_us = 10000;
  emulators::ColaEmulator emu(src, eo);
  REQUIRE(emu.start() == hal::Status::kOk);
  platform::TcpStream tcp("127.0.0.1", emu.port(), 500000);
  REQUIRE(tcp.connect() == hal::Status::kOk);
  platform::PosixClock clock;
  ColaScanner sc(tcp, clock, {});
  static hal::ScanFrame f;
  REQUIRE(collect(sc, &f, 5, 3000) == 5);
  CHECK(f.beam_count == sim::default_world().lidar.beam_count());
  emu.stop();
}
#endif
