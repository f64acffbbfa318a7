// The CAN encoder emulator through the decoder for every injected fault, and the three paths a
// recorded run takes: emulator -> decoder, emulator -> UDP -> driver (live, recorded like
// candump -l) and recorded log -> ReplayCanBus -> the same driver.
#include <doctest/doctest.h>

#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "can_encoder/can_wheel_encoder.hpp"
#include "can_encoder/encoder_decoder.hpp"
#include "can_log/candump.hpp"
#include "can_log/replay_can_bus.hpp"
#include "emulators/can_encoder_emulator.hpp"
#include "platform/posix_clock.hpp"
#include "platform/udp_can_bus.hpp"
#include "test_support.hpp"
#include "units/angle.hpp"

using poleslam::hal::CanFrame;
using poleslam::hal::Status;
using poleslam::hal::WheelIncrement;
namespace ce = poleslam::drivers::can_encoder;
namespace cl = poleslam::drivers::can_log;
namespace em = poleslam::emulators;

namespace {

using poleslam::units::kTwoPi;
constexpr double kCpr = 4096.0;
constexpr double kGear = 16.0;
constexpr double kRadPerCount = kTwoPi / (kCpr * kGear);

em::CanEncoderEmulatorConfig emu_config(uint64_t period_us = 20000) {
  em::CanEncoderEmulatorConfig c;
  c.left.node_id = 1;
  c.left.direction = +1;
  c.left.counts_per_rev = kCpr;
  c.left.gear_ratio = kGear;
  c.left.sequence_byte = 4;
  c.left.initial_counts = 0xFFFF0000u;  // wraps within the run
  c.right.node_id = 2;
  c.right.direction = -1;
  c.right.counts_per_rev = kCpr;
  c.right.gear_ratio = kGear;
  c.right.sequence_byte = 4;
  c.right.initial_counts = 0x00010000u;  // counts fall: wraps downwards
  c.right.tpdo_delay_us = 500;
  c.heartbeat_period_us = static_cast<uint32_t>(5 * period_us);
  return c;
}

ce::Config decoder_config() {
  ce::Config c;
  c.left.node_id = 1;
  c.left.direction = +1;
  c.left.counts_per_rev = kCpr;
  c.left.gear_ratio = kGear;
  c.left.sequence_byte = 4;
  c.right.node_id = 2;
  c.right.direction = -1;
  c.right.counts_per_rev = kCpr;
  c.right.gear_ratio = kGear;
  c.right.sequence_byte = 4;
  c.max_wheel_speed_radps = 20.0;
  c.jump_slack_rad = 0.02;
  c.stale_timeout_us = 100000;
  c.heartbeat_timeout_us = 350000;
  return c;
}

// A drive that accelerates, turns both ways and reverses: up to ~5 rad/s at the wheel.
em::EncoderSample sample(int k, uint64_t period_us = 20000) {
  const double t = k * static_cast<double>(period_us) * 1e-6;
  em::EncoderSample s;
  s.stamp_us = 5000000 + static_cast<uint64_t>(k) * period_us;
  s.left_angle_rad = 3.0 * t + 1.5 * std::sin(0.9 * t);
  s.right_angle_rad = 3.0 * t - 1.5 * std::sin(0.7 * t) - 0.2 * t * t;
  return s;
}

struct Run {
  std::vector<CanFrame> frames;
  std::vector<em::EncoderSample> samples;
};

Run emulate(int ticks, const std::vector<em::FaultSpec>& faults, uint64_t period_us = 20000) {
  em::CanEncoderEmulator emu(emu_config(period_us));
  for (const em::FaultSpec& f : faults) REQUIRE(emu.inject(f) == Status::kOk);
  Run run;
  CanFrame buf[em::CanEncoderEmulator::kMaxFramesPerStep];
  for (int k = 0; k < ticks; ++k) {
    run.samples.push_back(sample(k, period_us));
    const size_t n = emu.step(run.samples.back(), buf, em::CanEncoderEmulator::kMaxFramesPerStep);
    run.frames.insert(run.frames.end(), buf, buf + n);
  }
  return run;
}

std::vector<WheelIncrement> decode(const std::vector<CanFrame>& frames, ce::EncoderDecoder* dec) {
  std::vector<WheelIncrement> out;
  for (const CanFrame& f : frames) {
    WheelIncrement w;
    if (dec->on_frame(f, &w) == Status::kOk) out.push_back(w);
  }
  return out;
}

// Every increment must equal the quantised rotation between the two SYNC instants it spans.
// `counts_offset_after[side]` handles a boot-up (counter restarted at tick `boot_tick`).
void check_exact(const Run& run, const std::vector<WheelIncrement>& incs, uint64_t period_us,
                 int boot_side = -1, int boot_tick = -1) {
  em::CanEncoderEmulator ref(emu_config(period_us));
  auto counts = [&](int side, int k) -> uint32_t {
    const double a = side == 0 ? run.samples[k].left_angle_rad : run.samples[k].right_angle_rad;
    if (side == boot_side && k >= boot_tick) {
      const double a0 = side == 0 ? run.samples[boot_tick].left_angle_rad
                                  : run.samples[boot_tick].right_angle_rad;
      return ref.counts_for(side, a - a0);
    }
    return ref.counts_for(side, a);
  };
  for (const WheelIncrement& w : incs) {
    const int b = static_cast<int>((w.stamp_us - run.samples[0].stamp_us) / period_us);
    const int span = static_cast<int>(std::lround(w.dt_s * 1e6 / static_cast<double>(period_us)));
    const int a = b - span;
    REQUIRE(a >= 0);
    CAPTURE(b);
    CAPTURE(span);
    const int32_t dl = static_cast<int32_t>(counts(0, b) - counts(0, a));
    const int32_t dr = static_cast<int32_t>(counts(1, b) - counts(1, a));
    CHECK(w.left_rad == doctest::Approx(dl * kRadPerCount).epsilon(1e-12));
    CHECK(w.right_rad == doctest::Approx(-dr * kRadPerCount).epsilon(1e-12));
    CHECK(w.stamp_us == run.samples[b].stamp_us);
  }
}

}  // namespace

TEST_CASE("emulator without faults: one exact increment per SYNC after the first") {
  const Run run = emulate(200, {});
  ce::EncoderDecoder dec(decoder_config());
  const auto incs = decode(run.frames, &dec);
  // The first two SYNCs come before the first heartbeat reached both drives' supervision?
  // No: the heartbeat of tick 0 follows its TPDOs, so tick 0 is untrusted, tick 1 anchors.
  CHECK(incs.size() == 198);
  check_exact(run, incs, 20000);
  const ce::EncoderStats& s = dec.stats();
  CHECK(s.wheel[0].wraps >= 1);
  CHECK(s.wheel[1].wraps >= 1);
  CHECK(s.wheel[0].missing == 0);
  CHECK(s.wheel[0].duplicates == 0);
  CHECK(s.wheel[0].out_of_order == 0);
  CHECK(s.wheel[0].jumps == 0);
  CHECK(s.resyncs == 0);
  CHECK(s.wheel[0].untrusted == 1);
  CHECK(dec.healthy());
  double sum_l = 0;
  for (const auto& w : incs) sum_l += w.left_rad;
  const double truth = run.samples[199].left_angle_rad - run.samples[1].left_angle_rad;
  CHECK(std::fabs(sum_l - truth) < 1.5 * kRadPerCount);
}

TEST_CASE("emulator faults, one at a time: detected, counted, increments exact") {
  using F = em::InjectedFault;
  struct Case {
    const char* name;
    em::FaultSpec fault;
  };
  const Case cases[] = {
      {"drop", {F::kDrop, 0, 40, 2, 0}},
      {"duplicate", {F::kDuplicate, 1, 40, 3, 0}},
      {"reorder", {F::kReorder, 0, 40, 1, 0}},
      {"jump", {F::kJump, 1, 40, 1, 5000000}},
      {"silence", {F::kSilence, 0, 40, 10, 0}},
      {"boot-up", {F::kBootUp, 1, 40, 1, 0}},
      {"not operational", {F::kNotOperational, 0, 40, 10, 0}},
      {"drop SYNC", {F::kDropSync, 0, 40, 1, 0}},
      {"duplicate SYNC", {F::kDuplicateSync, 0, 40, 1, 0}},
  };
  for (const Case& c : cases) {
    CAPTURE(c.name);
    const Run run = emulate(100, {c.fault});
    ce::EncoderDecoder dec(decoder_config());
    const auto incs = decode(run.frames, &dec);
    const bool boot = c.fault.kind == F::kBootUp;
    check_exact(run, incs, 20000, boot ? c.fault.side : -1, boot ? 40 : -1);
    const ce::EncoderStats& s = dec.stats();
    const ce::WheelStats& w = s.wheel[c.fault.side];
    switch (c.fault.kind) {
      case F::kDrop:
        CHECK(w.missing == 2);
        CHECK(incs.size() == 98 - 2);
        break;
      case F::kDuplicate:
        CHECK(w.duplicates == 3);
        CHECK(incs.size() == 98);
        break;
      case F::kReorder:
        // L40 arrives after L41: epoch 40 lacks it (missing), L41 is on time and used, the
        // late L40 is rejected by its sequence byte.
        CHECK(w.out_of_order == 1);
        CHECK(w.missing == 1);
        CHECK(incs.size() == 98 - 1);
        break;
      case F::kJump:
        CHECK(w.jumps == 1);
        CHECK(incs.size() == 98 - 1);
        break;
      case F::kSilence:
        CHECK(w.stale_events == 1);
        CHECK(s.resyncs == 1);
        CHECK(w.missing >= 1);
        // 10 silent ticks + the tick that re-anchors; the sequence byte is re-learned at once
        CHECK(incs.size() == 98 - 11);
        break;
      case F::kBootUp:
        CHECK(w.boot_ups == 1);
        CHECK(s.resyncs == 1);
        CHECK(w.jumps == 0);
        break;
      case F::kNotOperational:
        CHECK(w.dead_events == 1);
        CHECK(s.resyncs == 1);
        // 10 ticks down + tick 50 (its TPDO precedes the 'operational' heartbeat) + re-anchor
        CHECK(incs.size() == 98 - 12);
        break;
      case F::kDropSync:
        CHECK(s.sync_missed == 1);
        // the TPDOs of the lost SYNC land in the previous epoch: rejected, never paired
        CHECK(s.wheel[0].out_of_order + s.wheel[0].duplicates >= 1);
        CHECK(incs.size() == 98 - 1);
        break;
      case F::kDuplicateSync:
        CHECK(s.sync_duplicates == 1);
        CHECK(incs.size() == 98);
        break;
    }
  }
}

TEST_CASE("all faults in one run: the sum of increments never contains a bad sample") {
  using F = em::InjectedFault;
  const std::vector<em::FaultSpec> faults = {
      {F::kDrop, 0, 20, 1, 0},        {F::kDuplicate, 1, 30, 1, 0},      {F::kReorder, 0, 40, 1, 0},
      {F::kJump, 1, 50, 1, -3000000}, {F::kSilence, 1, 60, 8, 0},        {F::kBootUp, 0, 90, 1, 0},
      {F::kDropSync, 0, 110, 1, 0},   {F::kDuplicateSync, 0, 120, 1, 0},
  };
  const Run run = emulate(150, faults);
  ce::EncoderDecoder dec(decoder_config());
  const auto incs = decode(run.frames, &dec);
  check_exact(run, incs, 20000, 0, 90);
  const ce::EncoderStats& s = dec.stats();
  CHECK(s.wheel[0].missing >= 1);
  CHECK(s.wheel[1].duplicates == 1);
  CHECK(s.wheel[0].out_of_order >= 2);
  CHECK(s.wheel[1].jumps == 1);
  CHECK(s.wheel[1].stale_events == 1);
  CHECK(s.wheel[0].boot_ups == 1);
  CHECK(s.sync_missed == 1);
  CHECK(s.sync_duplicates == 1);
  CHECK(s.resyncs == 2);  // after the silence and after the boot-up
}

TEST_CASE("the simulator's ticks feed the emulator through sample_from_tick") {
  struct FakeTick {  // same field names as sim::SimTick
    uint64_t stamp_us;
    double left_wheel_angle_rad, right_wheel_angle_rad;
  };
  const FakeTick t{123, 1.5, -2.5};
  const em::EncoderSample s = em::sample_from_tick(t);
  CHECK(s.stamp_us == 123);
  CHECK(s.left_angle_rad == 1.5);
  CHECK(s.right_angle_rad == -2.5);
  em::CanEncoderEmulator emu(emu_config());
  CHECK(emu.counts_for(0, kTwoPi) == 0xFFFF0000u + static_cast<uint32_t>(kCpr * kGear));
  CHECK(emu.counts_for(1, kTwoPi) == 0x00010000u - static_cast<uint32_t>(kCpr * kGear));
  CanFrame small[4];
  CHECK(emu.step(s, small, 4) == 0);  // buffer too small: nothing consumed
  CHECK(emu.ticks() == 0);
  for (int i = 0; i < 16; ++i) CHECK(emu.inject({}) == Status::kOk);
  CHECK(emu.inject({}) == Status::kOverflow);
}

namespace {

// Records what the driver received, as `candump -l` on the robot would.
class RecordingBus final : public poleslam::hal::CanBus {
 public:
  explicit RecordingBus(poleslam::hal::CanBus& inner) : inner_(inner) {}
  Status send(const CanFrame& f, uint32_t t) override { return inner_.send(f, t); }
  Status receive(CanFrame* out, uint32_t t) override {
    const Status s = inner_.receive(out, t);
    if (s == Status::kOk) log += cl::to_candump_line(*out, "can0");
    return s;
  }
  poleslam::hal::CanBusState state() const override { return inner_.state(); }
  poleslam::hal::CanBusStats stats() const override { return inner_.stats(); }
  std::string log;

 private:
  poleslam::hal::CanBus& inner_;
};

std::vector<WheelIncrement> replay(const std::string& text, ce::EncoderStats* stats,
                                   const ce::Config& config = decoder_config()) {
  std::vector<cl::CandumpRecord> recs;
  cl::ParseError e;
  REQUIRE_MESSAGE(cl::parse_candump_text(text, &recs, &e) == Status::kOk, cl::describe(e));
  cl::ReplayCanBus bus(std::move(recs), "can0");
  ce::AdapterConfig a;
  a.decoder = config;
  ce::CanWheelEncoder enc(bus, bus.clock(), a);
  REQUIRE(enc.init(nullptr) == Status::kOk);
  std::vector<WheelIncrement> out;
  for (;;) {
    WheelIncrement w;
    const Status s = enc.poll(&w, 1000000);
    if (s == Status::kOk) out.push_back(w);
    if (s == Status::kDisconnected) break;  // end of the log
  }
  if (stats != nullptr) *stats = enc.stats();
  return out;
}

void check_same(const std::vector<WheelIncrement>& a, const std::vector<WheelIncrement>& b,
                bool same_time) {
  REQUIRE(a.size() == b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    CAPTURE(i);
    CHECK(a[i].left_rad == b[i].left_rad);  // bit-exact: the same counts
    CHECK(a[i].right_rad == b[i].right_rad);
    if (same_time) {
      CHECK(a[i].stamp_us == b[i].stamp_us);
      CHECK(a[i].dt_s == b[i].dt_s);
    }
  }
}

}  // namespace

TEST_CASE("a candump log of the emulated run replays to the decoder's increments") {
  using F = em::InjectedFault;
  const Run run = emulate(120, {{F::kDrop, 0, 30, 1, 0}, {F::kJump, 1, 60, 1, 900000}});
  ce::EncoderDecoder dec(decoder_config());
  const auto direct = decode(run.frames, &dec);
  std::string text;
  for (const CanFrame& f : run.frames) text += cl::to_candump_line(f, "can0");
  ce::EncoderStats st;
  const auto replayed = replay(text, &st);
  check_same(direct, replayed, true);
  CHECK(st.wheel[0].missing == dec.stats().wheel[0].missing);
  CHECK(st.wheel[1].jumps == 1);
}

TEST_CASE("live path emulator -> UDP -> driver, recorded, replays to the same increments") {
  // 10 ms ticks paced in real time on loopback: about 1.5 s.
  constexpr uint64_t kPeriod = 10000;
  constexpr int kTicks = 150;
  using F = em::InjectedFault;
  const std::vector<em::FaultSpec> faults = {
      {F::kDrop, 0, 40, 1, 0}, {F::kDuplicate, 1, 60, 1, 0}, {F::kJump, 0, 80, 1, 2000000}};
  poleslam::platform::UdpCanBus drive_side, host_side;
  poleslam::platform::UdpCanConfig dc;
  dc.peer_port = 9;
  REQUIRE(drive_side.open(dc) == Status::kOk);
  poleslam::platform::UdpCanConfig hc;
  hc.peer_port = drive_side.local_port();
  hc.can.receive_buffer_bytes = 1 << 20;  // survive a stalled receiver on a busy host
  REQUIRE(host_side.open(hc) == Status::kOk);
  REQUIRE(drive_side.set_peer("127.0.0.1", host_side.local_port()) == Status::kOk);

  std::atomic<bool> drives_done{false};
  std::thread drives([&] {
    em::CanEncoderEmulator emu(emu_config(kPeriod));
    for (const auto& f : faults) (void)emu.inject(f);
    for (int k = 0; k < kTicks; ++k) {
      (void)emu.send_step(sample(k, kPeriod), drive_side, 100000);
      ::usleep(static_cast<useconds_t>(kPeriod));
    }
    drives_done.store(true);
  });
  poleslam::platform::PosixClock clock;
  RecordingBus rec(host_side);
  ce::AdapterConfig a;
  a.decoder = decoder_config();
  // A shared build machine can stall a thread for 100 ms; staleness is not what this tests.
  a.decoder.stale_timeout_us = 2000000;
  a.decoder.heartbeat_timeout_us = 2000000;
  ce::CanWheelEncoder enc(rec, clock, a);
  REQUIRE(enc.init(nullptr) == Status::kOk);
  std::vector<WheelIncrement> live;
  // Runs until the drives finished and the queue is drained (one quiet poll), 20 s at most.
  const uint64_t give_up = clock.now_us() + 20000000;
  while (clock.now_us() < give_up) {
    const bool finished = drives_done.load();
    WheelIncrement w;
    const Status s = enc.poll(&w, 100000);
    if (s == Status::kOk) live.push_back(w);
    if (s == Status::kTimeout && finished) break;
  }
  drives.join();
  {
    const ce::EncoderStats& s = enc.stats();
    MESSAGE("live: incs " << live.size() << " missing " << s.wheel[0].missing << "/"
                          << s.wheel[1].missing << " jumps " << s.wheel[0].jumps << "/"
                          << s.wheel[1].jumps << " stale " << s.wheel[0].stale_events << "/"
                          << s.wheel[1].stale_events << " untrusted " << s.wheel[0].untrusted << "/"
                          << s.wheel[1].untrusted << " anchors " << s.anchors << " dup "
                          << s.wheel[0].duplicates << "/" << s.wheel[1].duplicates << " ooo "
                          << s.wheel[0].out_of_order << "/" << s.wheel[1].out_of_order << " sync "
                          << s.sync_frames);
  }
  // Loopback UDP loses nothing here; the live run saw the injected faults.
  CHECK(enc.stats().wheel[0].missing == 1);
  CHECK(enc.stats().wheel[1].duplicates == 1);
  CHECK(enc.stats().wheel[0].jumps == 1);
  CHECK(live.size() == static_cast<size_t>(kTicks - 2 - 2));

  // The same emulated run decoded directly: the same rotations (times differ: live stamps).
  const Run run = emulate(kTicks, faults, kPeriod);
  ce::EncoderDecoder dec(a.decoder);
  const auto direct = decode(run.frames, &dec);
  check_same(direct, live, false);

  // The recorded log replays through the same driver to exactly the live increments.
  ce::EncoderStats replay_stats;
  const auto replayed = replay(rec.log, &replay_stats, a.decoder);
  check_same(live, replayed, true);
  CHECK(replay_stats.wheel[0].missing == enc.stats().wheel[0].missing);
  CHECK(replay_stats.wheel[0].jumps == enc.stats().wheel[0].jumps);
}

TEST_CASE("the committed log tests/data/can/encoders_faults.log") {
  using F = em::InjectedFault;
  // How the file was made (set POLESLAM_REGEN_CAN_LOG=1 to rewrite it):
  const Run run = emulate(60, {{F::kDrop, 0, 10, 1, 0},
                               {F::kDuplicate, 1, 15, 1, 0},
                               {F::kReorder, 0, 20, 1, 0},
                               {F::kJump, 1, 30, 1, 700000},
                               {F::kDropSync, 0, 40, 1, 0}});
  std::string text;
  for (const CanFrame& f : run.frames) text += cl::to_candump_line(f, "can0");
  const std::string path = poleslam::test::data_path("can/encoders_faults.log");
  if (std::getenv("POLESLAM_REGEN_CAN_LOG") != nullptr) {
    std::ofstream(path) << text;
  }
  std::ifstream in(path);
  REQUIRE_MESSAGE(in.good(), path);
  std::stringstream ss;
  ss << in.rdbuf();
  CHECK(ss.str() == text);  // the emulator is deterministic and the writer stable
  ce::EncoderStats st;
  const auto incs = replay(ss.str(), &st);
  ce::EncoderDecoder dec(decoder_config());
  check_same(decode(run.frames, &dec), incs, true);
  check_exact(run, incs, 20000);
  CHECK(st.wheel[0].missing == 2);  // the dropped frame and the late (reordered) one
  CHECK(st.wheel[1].duplicates == 1);
  CHECK(st.wheel[0].out_of_order == 2);  // the late frame + tick 40's TPDO in epoch 39
  CHECK(st.wheel[1].jumps == 1);
  CHECK(st.sync_missed == 1);
  CHECK(incs.size() == 58 - 4);  // one epoch lost to each of drop/reorder/jump/SYNC
}
