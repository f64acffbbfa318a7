// EncoderDecoder driven with hand-constructed frames: every fault of the fault table, with the
// exact increments and counters it must produce.
#include <doctest/doctest.h>

#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include "can_encoder/encoder_decoder.hpp"
#include "units/angle.hpp"

using poleslam::hal::CanFrame;
using poleslam::hal::Status;
using poleslam::hal::WheelIncrement;
namespace ce = poleslam::drivers::can_encoder;

namespace {

using poleslam::units::kTwoPi;
// cpr 1000 x gear 10: one count = 2pi / 10000 rad at the wheel.
constexpr double kRadPerCount = kTwoPi / 10000.0;

ce::Config sync_config(bool with_seq = false) {
  ce::Config c;
  c.left.node_id = 1;
  c.left.counts_per_rev = 1000;
  c.left.gear_ratio = 10;
  c.left.direction = +1;
  c.right.node_id = 2;
  c.right.counts_per_rev = 1000;
  c.right.gear_ratio = 10;
  c.right.direction = -1;  // mirrored motor: counts fall when the right wheel drives forward
  if (with_seq) {
    c.left.sequence_byte = 4;
    c.right.sequence_byte = 4;
  }
  c.pairing = ce::Pairing::kSync;
  c.sync_has_counter = true;
  c.sync_counter_overflow = 240;
  c.max_wheel_speed_radps = 20.0;
  c.jump_slack_rad = 0.01;
  c.resync_after = 3;
  c.stale_timeout_us = 100000;
  return c;
}

CanFrame sync_frame(uint8_t counter, uint64_t t) {
  CanFrame f;
  f.id = 0x080;
  f.dlc = 1;
  f.data[0] = counter;
  f.stamp_us = t;
  return f;
}

/// A SYNC without a counter byte (DLC 0).
CanFrame bare(uint64_t t) {
  CanFrame f;
  f.id = 0x080;
  f.stamp_us = t;
  return f;
}

CanFrame tpdo(uint8_t node, uint32_t counts, uint64_t t, int seq = -1) {
  CanFrame f;
  f.id = 0x180 + node;
  f.dlc = seq >= 0 ? 5 : 4;
  f.data[0] = static_cast<uint8_t>(counts);
  f.data[1] = static_cast<uint8_t>(counts >> 8);
  f.data[2] = static_cast<uint8_t>(counts >> 16);
  f.data[3] = static_cast<uint8_t>(counts >> 24);
  if (seq >= 0) f.data[4] = static_cast<uint8_t>(seq);
  f.stamp_us = t;
  return f;
}

CanFrame heartbeat(uint8_t node, uint8_t state, uint64_t t) {
  CanFrame f;
  f.id = 0x700 + node;
  f.dlc = 1;
  f.data[0] = state;
  f.stamp_us = t;
  return f;
}

struct Harness {
  explicit Harness(const ce::Config& c) : dec(c) {}
  ce::EncoderDecoder dec;
  std::vector<WheelIncrement> incs;
  Status feed(const CanFrame& f) {
    WheelIncrement w;
    const Status s = dec.on_frame(f, &w);
    if (s == Status::kOk) incs.push_back(w);
    return s;
  }
  // One SYNC epoch: SYNC at t, left TPDO at t+200, right at t+400.
  void epoch(uint8_t counter, uint64_t t, uint32_t l, uint32_t r, int lseq = -1, int rseq = -1) {
    feed(sync_frame(counter, t));
    feed(tpdo(1, l, t + 200, lseq));
    feed(tpdo(2, r, t + 400, rseq));
  }
  // Increment i turned the wheels by these encoder counts.
  void check_counts(size_t i, double left, double right) const {
    CHECK(incs[i].left_rad == doctest::Approx(left * kRadPerCount));
    CHECK(incs[i].right_rad == doctest::Approx(right * kRadPerCount));
  }
};

constexpr uint64_t kT0 = 1000000;
constexpr uint64_t kP = 20000;  // 50 Hz

}  // namespace

TEST_CASE("config validation names the bad field and an invalid config refuses to decode") {
  const char* why = nullptr;
  CHECK(ce::EncoderDecoder::validate(sync_config(), &why) == Status::kOk);
  CHECK(why == nullptr);
  ce::Config c = sync_config();
  c.right.node_id = 1;
  CHECK(ce::EncoderDecoder::validate(c, &why) == Status::kInvalidArgument);
  CHECK(std::string(why).find("node_id") != std::string::npos);
  c = sync_config();
  c.left.position_offset = 6;  // 6 + 4 > 8
  CHECK(ce::EncoderDecoder::validate(c, &why) == Status::kInvalidArgument);
  c = sync_config();
  c.left.sequence_byte = 2;  // inside the position bytes
  CHECK(ce::EncoderDecoder::validate(c, &why) == Status::kInvalidArgument);
  c = sync_config();
  c.left.gear_ratio = 0.0;
  CHECK(ce::EncoderDecoder::validate(c, &why) == Status::kInvalidArgument);
  c = sync_config();
  c.left.direction = 0;
  CHECK(ce::EncoderDecoder::validate(c, &why) == Status::kInvalidArgument);
  c = sync_config();
  c.sync_counter_overflow = 1;
  CHECK(ce::EncoderDecoder::validate(c, &why) == Status::kInvalidArgument);
  c = sync_config();
  c.left.position_bits = 20;
  CHECK(ce::EncoderDecoder::validate(c, &why) == Status::kInvalidArgument);
  c = sync_config();
  c.stale_timeout_us = 0;
  CHECK(ce::EncoderDecoder::validate(c, &why) == Status::kInvalidArgument);

  ce::EncoderDecoder bad(c);
  WheelIncrement w;
  CHECK(bad.on_frame(sync_frame(1, kT0), &w) == Status::kInvalidArgument);
  CHECK(bad.check(kT0) == Status::kInvalidArgument);
  ce::EncoderDecoder good(sync_config());
  CHECK(good.on_frame(sync_frame(1, kT0), nullptr) == Status::kInvalidArgument);
}

TEST_CASE("SYNC pairing: first pair anchors, then exact increments with sign, gear and SYNC time") {
  Harness h(sync_config());
  uint32_t l = 5000, r = 70000;
  h.epoch(1, kT0, l, r);
  CHECK(h.incs.empty());
  CHECK(h.dec.stats().anchors == 1);
  for (int k = 1; k <= 5; ++k) {
    l += 100;  // left forward
    r -= 250;  // right forward (mirrored)
    h.epoch(static_cast<uint8_t>(1 + k), kT0 + k * kP, l, r);
  }
  REQUIRE(h.incs.size() == 5);
  for (size_t i = 0; i < h.incs.size(); ++i) {
    CHECK(h.incs[i].left_rad == doctest::Approx(100 * kRadPerCount).epsilon(1e-12));
    CHECK(h.incs[i].right_rad == doctest::Approx(250 * kRadPerCount).epsilon(1e-12));
    CHECK(h.incs[i].dt_s == doctest::Approx(0.02));
    CHECK(h.incs[i].stamp_us == kT0 + (i + 1) * kP);  // the SYNC stamp: latch instant
  }
  const ce::EncoderStats& s = h.dec.stats();
  CHECK(s.increments == 5);
  CHECK(s.sync_frames == 6);
  CHECK(s.wheel[0].samples_used == 6);
  CHECK(s.wheel[1].samples_used == 6);
  CHECK(s.wheel[0].missing == 0);
  CHECK(s.incomplete_epochs == 0);
  CHECK(h.dec.healthy());
  CHECK(h.dec.counts_to_rad(ce::Side::kRight, -250) == doctest::Approx(250 * kRadPerCount));
}

TEST_CASE("32-bit wrap-around in both directions gives the short-way increment") {
  Harness h(sync_config());
  uint32_t l = 0xFFFFFF00u, r = 0x00000080u;
  h.epoch(1, kT0, l, r);
  h.epoch(2, kT0 + kP, l + 0x200u, r - 0x100u);  // l wraps up past 0, r wraps down past 0
  REQUIRE(h.incs.size() == 1);
  h.check_counts(0, 512, 256);
  CHECK(h.dec.stats().wheel[0].wraps == 1);
  CHECK(h.dec.stats().wheel[1].wraps == 1);
  // Backwards over the wrap: left goes back below 0xFFFFFFFF.
  h.epoch(3, kT0 + 2 * kP, l + 0x80u, r - 0x100u);
  REQUIRE(h.incs.size() == 2);
  CHECK(h.incs[1].left_rad == doctest::Approx(-384 * kRadPerCount));
  CHECK(h.incs[1].right_rad == doctest::Approx(0.0));
  CHECK(h.dec.stats().wheel[0].wraps == 2);
}

TEST_CASE("16-bit counters wrap at 2^16 and ignore the unused bytes") {
  ce::Config c = sync_config();
  c.left.position_bits = 16;
  c.left.position_offset = 2;  // counts in bytes 2..3
  c.right.position_bits = 16;
  c.right.position_offset = 2;
  Harness h(c);
  auto frame16 = [](uint8_t node, uint16_t v, uint64_t t, uint8_t junk) {
    CanFrame f;
    f.id = 0x180 + node;
    f.dlc = 4;
    f.data[0] = junk;
    f.data[1] = junk;
    f.data[2] = static_cast<uint8_t>(v);
    f.data[3] = static_cast<uint8_t>(v >> 8);
    f.stamp_us = t;
    return f;
  };
  h.feed(sync_frame(1, kT0));
  h.feed(frame16(1, 0xFFC0, kT0 + 100, 0x11));
  h.feed(frame16(2, 0x0010, kT0 + 200, 0x22));
  h.feed(sync_frame(2, kT0 + kP));
  h.feed(frame16(1, 0x0040, kT0 + kP + 100, 0x99));
  h.feed(frame16(2, 0xFFF0, kT0 + kP + 200, 0x77));
  REQUIRE(h.incs.size() == 1);
  h.check_counts(0, 128, 32);
  CHECK(h.dec.stats().wheel[0].wraps == 1);
  CHECK(h.dec.stats().wheel[1].wraps == 1);
}

TEST_CASE("missing TPDO: no increment for that epoch, the next one spans both") {
  Harness h(sync_config());
  h.epoch(1, kT0, 1000, 1000);
  h.epoch(2, kT0 + kP, 1100, 900);
  // epoch 3: left TPDO lost
  h.feed(sync_frame(3, kT0 + 2 * kP));
  h.feed(tpdo(2, 800, kT0 + 2 * kP + 400));
  CHECK(h.incs.size() == 1);
  h.epoch(4, kT0 + 3 * kP, 1300, 700);
  REQUIRE(h.incs.size() == 2);
  h.check_counts(1, 200, 200);
  CHECK(h.incs[1].dt_s == doctest::Approx(0.04));
  CHECK(h.dec.stats().wheel[0].missing == 1);
  CHECK(h.dec.stats().wheel[1].missing == 0);
  CHECK(h.dec.stats().incomplete_epochs == 1);
}

TEST_CASE("duplicated TPDO within an epoch is counted and ignored") {
  Harness h(sync_config());
  h.epoch(1, kT0, 1000, 1000);
  h.feed(sync_frame(2, kT0 + kP));
  h.feed(tpdo(1, 1100, kT0 + kP + 200));
  CHECK(h.feed(tpdo(1, 1100, kT0 + kP + 250)) == Status::kWouldBlock);
  CHECK(h.dec.last_fault() == ce::Fault::kDuplicate);
  CHECK(h.feed(tpdo(2, 900, kT0 + kP + 400)) == Status::kOk);
  CHECK(h.feed(tpdo(2, 900, kT0 + kP + 450)) == Status::kWouldBlock);  // after the pair
  REQUIRE(h.incs.size() == 1);
  CHECK(h.incs[0].left_rad == doctest::Approx(100 * kRadPerCount));
  CHECK(h.dec.stats().wheel[0].duplicates == 1);
  CHECK(h.dec.stats().wheel[1].duplicates == 1);
  CHECK(h.dec.stats().increments == 1);
}

TEST_CASE("without a sequence byte, two different TPDOs in one epoch poison that epoch") {
  Harness h(sync_config());
  h.epoch(1, kT0, 1000, 1000);
  h.feed(sync_frame(2, kT0 + kP));
  h.feed(tpdo(1, 1100, kT0 + kP + 200));
  h.feed(tpdo(1, 1200, kT0 + kP + 250));  // which one belongs to SYNC 2? unknown
  CHECK(h.dec.last_fault() == ce::Fault::kOutOfOrder);
  h.feed(tpdo(2, 900, kT0 + kP + 400));
  CHECK(h.incs.empty());
  h.epoch(3, kT0 + 2 * kP, 1300, 800);
  REQUIRE(h.incs.size() == 1);
  h.check_counts(0, 300, 200);
  CHECK(h.incs[0].dt_s == doctest::Approx(0.04));
  CHECK(h.dec.stats().wheel[0].out_of_order == 1);
}

TEST_CASE("sequence byte: a frame reordered across a SYNC is rejected, never paired wrongly") {
  Harness h(sync_config(true));
  h.epoch(1, kT0, 1000, 1000, 10, 50);
  h.epoch(2, kT0 + kP, 1100, 900, 11, 51);
  // Left frames of epochs 3 and 4 swap places: L4 arrives after SYNC 3, L3 after SYNC 4.
  h.feed(sync_frame(3, kT0 + 2 * kP));
  h.feed(tpdo(1, 1300, kT0 + 2 * kP + 200, 13));  // L4 (ahead of its SYNC)
  CHECK(h.dec.last_fault() == ce::Fault::kOutOfOrder);
  h.feed(tpdo(2, 800, kT0 + 2 * kP + 400, 52));
  CHECK(h.incs.size() == 1);
  h.feed(sync_frame(4, kT0 + 3 * kP));
  h.feed(tpdo(1, 1200, kT0 + 3 * kP + 200, 12));  // L3 (late)
  CHECK(h.dec.last_fault() == ce::Fault::kOutOfOrder);
  h.feed(tpdo(2, 700, kT0 + 3 * kP + 400, 53));
  CHECK(h.incs.size() == 1);
  h.epoch(5, kT0 + 4 * kP, 1400, 600, 14, 54);
  REQUIRE(h.incs.size() == 2);
  h.check_counts(1, 300, 300);
  CHECK(h.incs[1].dt_s == doctest::Approx(0.06));
  CHECK(h.dec.stats().wheel[0].out_of_order == 2);
  CHECK(h.dec.stats().incomplete_epochs == 2);
  CHECK(h.dec.stats().resyncs == 0);
}

TEST_CASE("sequence byte: a repeated old frame after a SYNC is a duplicate; lost frames count") {
  Harness h(sync_config(true));
  h.epoch(1, kT0, 1000, 1000, 200, 7);
  h.feed(sync_frame(2, kT0 + kP));
  h.feed(tpdo(1, 1000, kT0 + kP + 200, 200));  // same seq as epoch 1: repeated frame
  CHECK(h.dec.last_fault() == ce::Fault::kDuplicate);
  h.feed(tpdo(2, 900, kT0 + kP + 400, 8));
  CHECK(h.incs.empty());
  // epoch 3 fine (seq advanced by 2 over 2 epochs)
  h.epoch(3, kT0 + 2 * kP, 1200, 800, 202, 9);
  REQUIRE(h.incs.size() == 1);
  h.check_counts(0, 200, 200);
  CHECK(h.dec.stats().wheel[0].duplicates == 1);
  // an old frame (seq behind) arriving alone in an epoch
  h.feed(sync_frame(4, kT0 + 3 * kP));
  h.feed(tpdo(1, 1100, kT0 + 3 * kP + 200, 201));
  CHECK(h.dec.last_fault() == ce::Fault::kOutOfOrder);
  CHECK(h.dec.stats().wheel[0].out_of_order == 1);
  // sequence wraps 255 -> 0 without complaint
  Harness w(sync_config(true));
  w.epoch(1, kT0, 0, 0, 255, 255);
  w.epoch(2, kT0 + kP, 10, 0xFFFFFFF6u, 0, 0);
  REQUIRE(w.incs.size() == 1);
  CHECK(w.incs[0].right_rad == doctest::Approx(10 * kRadPerCount));
  CHECK(w.dec.stats().wheel[0].out_of_order == 0);
}

TEST_CASE("impossible jump is rejected; the next good sample measures the full rotation") {
  Harness h(sync_config());
  h.epoch(1, kT0, 1000, 1000);
  h.epoch(2, kT0 + kP, 1100, 900);
  // 20 rad/s * 0.02 s = 0.4 rad = 637 counts (+ slack 16): 50000 counts is impossible.
  h.feed(sync_frame(3, kT0 + 2 * kP));
  h.feed(tpdo(1, 1200 + 50000, kT0 + 2 * kP + 200));
  CHECK(h.dec.last_fault() == ce::Fault::kJump);
  h.feed(tpdo(2, 800, kT0 + 2 * kP + 400));
  CHECK(h.incs.size() == 1);
  h.epoch(4, kT0 + 3 * kP, 1300, 700);
  REQUIRE(h.incs.size() == 2);
  h.check_counts(1, 200, 200);
  CHECK(h.dec.stats().wheel[0].jumps == 1);
  CHECK(h.dec.stats().resyncs == 0);
  // Fast but possible rotation (600 counts in 20 ms = 18.8 rad/s) is accepted.
  h.epoch(5, kT0 + 4 * kP, 1900, 100);
  REQUIRE(h.incs.size() == 3);
  CHECK(h.incs[2].left_rad == doctest::Approx(600 * kRadPerCount));
  CHECK(h.dec.stats().wheel[0].jumps == 1);
}

TEST_CASE("a counter reset (persistent consistent jump) re-anchors without an increment") {
  Harness h(sync_config());
  h.epoch(1, kT0, 1000000, 1000);
  h.epoch(2, kT0 + kP, 1000100, 900);
  // The left drive re-homed: its counter now reads near 0 and keeps counting.
  h.epoch(3, kT0 + 2 * kP, 100, 800);
  h.epoch(4, kT0 + 3 * kP, 200, 700);
  CHECK(h.dec.stats().wheel[0].jumps == 2);
  CHECK(h.incs.size() == 1);
  h.epoch(5, kT0 + 4 * kP, 300, 600);  // third consistent rejection: resync here
  CHECK(h.dec.stats().wheel[0].jumps == 3);
  CHECK(h.dec.stats().resyncs == 1);
  CHECK(h.incs.size() == 1);  // nothing invented across the reset
  h.epoch(6, kT0 + 5 * kP, 400, 500);
  REQUIRE(h.incs.size() == 2);
  h.check_counts(1, 100, 100);
  CHECK(h.incs[1].dt_s == doctest::Approx(0.02));
}

TEST_CASE("inconsistent glitches never trigger a resync") {
  Harness h(sync_config());
  h.epoch(1, kT0, 1000, 1000);
  h.epoch(2, kT0 + kP, 999000, 1000);       // glitch
  h.epoch(3, kT0 + 2 * kP, 5000000, 1000);  // another, unrelated glitch
  h.epoch(4, kT0 + 3 * kP, 700000, 1000);   // and another
  CHECK(h.dec.stats().wheel[0].jumps == 3);
  CHECK(h.dec.stats().resyncs == 0);
  h.epoch(5, kT0 + 4 * kP, 1100, 1000);
  REQUIRE(h.incs.size() == 1);
  CHECK(h.incs[0].left_rad == doctest::Approx(100 * kRadPerCount));
  CHECK(h.incs[0].dt_s == doctest::Approx(0.08));
}

TEST_CASE("stale wheel: reported as kStale, no increment, re-anchors when it returns") {
  Harness h(sync_config());
  h.epoch(1, kT0, 1000, 1000);
  h.epoch(2, kT0 + kP, 1100, 900);
  CHECK(h.incs.size() == 1);
  // Right drive silent for 8 epochs (160 ms > 100 ms stale timeout).
  Status last = Status::kOk;
  for (int k = 3; k <= 10; ++k) {
    h.feed(sync_frame(static_cast<uint8_t>(k), kT0 + (k - 1) * kP));
    last = h.feed(tpdo(1, 1100 + 100 * (k - 2), kT0 + (k - 1) * kP + 200));
  }
  CHECK(last == Status::kStale);
  CHECK(h.dec.health(ce::Side::kRight).stale);
  CHECK_FALSE(h.dec.health(ce::Side::kLeft).stale);
  CHECK(h.dec.stats().wheel[1].stale_events == 1);
  CHECK(h.incs.size() == 1);
  CHECK(h.dec.check(kT0 + 10 * kP) == Status::kStale);
  // Right comes back: the first pair re-anchors, the next one is a normal increment.
  h.epoch(11, kT0 + 10 * kP, 2000, 0);
  CHECK(h.incs.size() == 1);
  CHECK(h.dec.stats().resyncs == 1);
  CHECK_FALSE(h.dec.health(ce::Side::kRight).stale);
  h.epoch(12, kT0 + 11 * kP, 2100, 0xFFFFFF9Cu);
  REQUIRE(h.incs.size() == 2);
  h.check_counts(1, 100, 100);
  CHECK(h.dec.check(kT0 + 11 * kP + 1000) == Status::kOk);
  // missing was counted only until the wheel went stale (not for every stale epoch)
  CHECK(h.dec.stats().wheel[1].missing >= 1);
  CHECK(h.dec.stats().wheel[1].missing <= 5);
}

TEST_CASE("check() detects a silent bus by time alone, and a never-seen wheel goes stale") {
  Harness h(sync_config());
  CHECK(h.dec.check(kT0) == Status::kOk);
  CHECK(h.dec.check(kT0 + 50000) == Status::kOk);
  CHECK(h.dec.check(kT0 + 100001) == Status::kStale);
  CHECK(h.dec.last_fault() == ce::Fault::kStale);
  CHECK(h.dec.stats().wheel[0].stale_events == 1);
  CHECK(h.dec.stats().wheel[1].stale_events == 1);
  CHECK(h.dec.check(kT0 + 200000) == Status::kStale);
  CHECK(h.dec.stats().wheel[0].stale_events == 1);  // a transition, counted once
}

TEST_CASE("heartbeat: untrusted before the first heartbeat, dead when not operational or silent") {
  ce::Config c = sync_config();
  c.heartbeat_timeout_us = 300000;
  Harness h(c);
  h.epoch(1, kT0, 1000, 1000);
  CHECK(h.dec.stats().wheel[0].untrusted == 1);
  CHECK(h.dec.stats().anchors == 0);
  h.feed(heartbeat(1, 0x05, kT0 + 1000));
  h.feed(heartbeat(2, 0x85, kT0 + 1100));  // toggle bit set: still operational
  h.epoch(2, kT0 + kP, 1100, 900);
  CHECK(h.dec.stats().anchors == 1);
  h.epoch(3, kT0 + 2 * kP, 1200, 800);
  REQUIRE(h.incs.size() == 1);
  // The right drive drops to pre-operational.
  CHECK(h.feed(heartbeat(2, 0x7F, kT0 + 2 * kP + 1000)) == Status::kStale);
  CHECK(h.dec.last_fault() == ce::Fault::kDeadDrive);
  CHECK(h.dec.health(ce::Side::kRight).dead);
  CHECK(h.dec.health(ce::Side::kRight).nmt == ce::NmtState::kPreOperational);
  h.epoch(4, kT0 + 3 * kP, 1300, 700);
  CHECK(h.incs.size() == 1);
  CHECK(h.dec.stats().wheel[1].untrusted == 2);  // epoch 1 (no heartbeat yet) + epoch 4
  CHECK(h.dec.stats().wheel[1].dead_events == 1);
  h.feed(heartbeat(2, 0x05, kT0 + 3 * kP + 1000));
  h.epoch(5, kT0 + 4 * kP, 1400, 600);  // re-anchor
  h.epoch(6, kT0 + 5 * kP, 1500, 500);
  REQUIRE(h.incs.size() == 2);
  CHECK(h.incs[1].left_rad == doctest::Approx(100 * kRadPerCount));
  CHECK(h.dec.stats().resyncs == 1);
  // Heartbeat of the left drive stops: dead after 300 ms although TPDOs keep coming.
  h.feed(heartbeat(2, 0x05, kT0 + 5 * kP + 2000));
  CHECK(h.dec.check(kT0 + 1000 + 300001) == Status::kStale);
  CHECK(h.dec.health(ce::Side::kLeft).dead);
  CHECK(h.dec.stats().wheel[0].dead_events == 1);
}

TEST_CASE("boot-up heartbeat: counter restart does not become a rotation") {
  Harness h(sync_config());
  h.epoch(1, kT0, 500000, 1000);
  h.epoch(2, kT0 + kP, 500100, 900);
  REQUIRE(h.incs.size() == 1);
  h.feed(heartbeat(1, 0x00, kT0 + kP + 5000));  // left drive rebooted
  CHECK(h.dec.last_fault() == ce::Fault::kBootUp);
  CHECK(h.dec.stats().wheel[0].boot_ups == 1);
  h.feed(heartbeat(1, 0x05, kT0 + kP + 6000));
  h.epoch(3, kT0 + 2 * kP, 0, 800);  // counter restarted at 0: accepted as a new reference
  CHECK(h.incs.size() == 1);
  CHECK(h.dec.stats().wheel[0].jumps == 0);
  h.epoch(4, kT0 + 3 * kP, 100, 700);
  REQUIRE(h.incs.size() == 2);
  h.check_counts(1, 100, 100);
  CHECK(h.dec.stats().resyncs == 1);
}

TEST_CASE("SYNC counter: missed, duplicated, out-of-order and malformed SYNCs") {
  Harness h(sync_config());
  h.epoch(239, kT0, 1000, 1000);
  h.epoch(240, kT0 + kP, 1100, 900);
  h.epoch(1, kT0 + 2 * kP, 1200, 800);  // 240 -> 1: counter wrap, not a gap
  CHECK(h.dec.stats().sync_missed == 0);
  REQUIRE(h.incs.size() == 2);
  // SYNC 2 lost: 1 -> 3
  h.epoch(3, kT0 + 4 * kP, 1400, 600);
  CHECK(h.dec.stats().sync_missed == 1);
  REQUIRE(h.incs.size() == 3);
  CHECK(h.incs[2].left_rad == doctest::Approx(200 * kRadPerCount));
  CHECK(h.incs[2].dt_s == doctest::Approx(0.04));
  // duplicate SYNC: ignored, epoch stays open
  h.feed(sync_frame(4, kT0 + 5 * kP));
  h.feed(tpdo(1, 1500, kT0 + 5 * kP + 200));
  CHECK(h.feed(sync_frame(4, kT0 + 5 * kP + 300)) == Status::kWouldBlock);
  CHECK(h.dec.last_fault() == ce::Fault::kDuplicate);
  h.feed(tpdo(2, 500, kT0 + 5 * kP + 400));
  REQUIRE(h.incs.size() == 4);
  CHECK(h.dec.stats().sync_duplicates == 1);
  // out-of-order (old) SYNC
  h.feed(sync_frame(2, kT0 + 5 * kP + 500));
  CHECK(h.dec.last_fault() == ce::Fault::kOutOfOrder);
  CHECK(h.dec.stats().sync_out_of_order == 1);
  // malformed: counter 0, counter > overflow, no counter byte
  CHECK(h.feed(sync_frame(0, kT0 + 6 * kP)) == Status::kMalformed);
  CHECK(h.feed(sync_frame(241, kT0 + 6 * kP)) == Status::kMalformed);
  CanFrame bare = sync_frame(5, kT0 + 6 * kP);
  bare.dlc = 0;
  CHECK(h.feed(bare) == Status::kMalformed);
  CHECK(h.dec.stats().sync_malformed == 3);
  CHECK(h.incs.size() == 4);
}

TEST_CASE("a SYNC with a counter gap but no later stamp is refused whole: the gap counts once") {
  Harness h(sync_config());
  h.epoch(1, kT0, 1000, 1000);
  // Counter 3 (SYNC 2 lost) stamped like SYNC 1: out of order, and the gap is not counted yet.
  CHECK(h.feed(sync_frame(3, kT0)) == Status::kWouldBlock);
  CHECK(h.dec.last_fault() == ce::Fault::kOutOfOrder);
  CHECK(h.dec.stats().sync_out_of_order == 1);
  CHECK(h.dec.stats().sync_missed == 0);
  // The same counter, properly stamped: one SYNC missed, counted here and only here.
  h.epoch(3, kT0 + 2 * kP, 1200, 800);
  CHECK(h.dec.stats().sync_missed == 1);
  h.epoch(4, kT0 + 3 * kP, 1300, 700);
  CHECK(h.dec.stats().sync_missed == 1);
  REQUIRE(h.incs.size() == 2);
  CHECK(h.incs[0].dt_s == doctest::Approx(2 * kP * 1e-6));
  // SYNC 5 arrives but is refused for its stamp; 6 then shows the gap 4 -> 6, which holds no
  // lost SYNC: 5 is counted once, as out of order, not also as missed.
  CHECK(h.feed(sync_frame(5, kT0 + 3 * kP)) == Status::kWouldBlock);
  CHECK(h.dec.stats().sync_out_of_order == 2);
  h.epoch(6, kT0 + 5 * kP, 1500, 500);
  CHECK(h.dec.stats().sync_missed == 1);
  REQUIRE(h.incs.size() == 3);
  CHECK(h.incs[2].dt_s == doctest::Approx(2 * kP * 1e-6));
  // The refused counter is forgotten once a SYNC is accepted: 6 -> 8 is one missed SYNC.
  h.epoch(8, kT0 + 7 * kP, 1700, 300);
  CHECK(h.dec.stats().sync_missed == 2);
}

TEST_CASE("SYNC without counter: DLC 0 SYNC opens epochs") {
  ce::Config c = sync_config();
  c.sync_has_counter = false;
  Harness h(c);
  h.feed(bare(kT0));
  h.feed(tpdo(1, 10, kT0 + 100));
  h.feed(tpdo(2, 10, kT0 + 200));
  h.feed(bare(kT0 + kP));
  h.feed(tpdo(1, 20, kT0 + kP + 100));
  h.feed(tpdo(2, 0, kT0 + kP + 200));
  REQUIRE(h.incs.size() == 1);
  h.check_counts(0, 10, 10);
  // A SYNC stamped like the open epoch's (found by fuzz_can_encoder: counter-less SYNCs at one
  // stamp gave an increment of dt_s == 0) is out of order: no epoch, no increment.
  CHECK(h.feed(bare(kT0 + kP)) == Status::kWouldBlock);
  CHECK(h.dec.last_fault() == ce::Fault::kOutOfOrder);
  CHECK(h.dec.stats().sync_out_of_order == 1);
  h.feed(tpdo(1, 25, kT0 + kP + 300));
  h.feed(tpdo(2, 0, kT0 + kP + 400));
  CHECK(h.incs.size() == 1);
  h.feed(bare(kT0 + 2 * kP));
  h.feed(tpdo(1, 30, kT0 + 2 * kP + 100));
  h.feed(tpdo(2, 0, kT0 + 2 * kP + 200));
  REQUIRE(h.incs.size() == 2);
  CHECK(h.incs[1].dt_s == doctest::Approx(kP * 1e-6));
  h.check_counts(1, 10, 0);
}

TEST_CASE("malformed, foreign, RTR, extended and error frames never disturb the increments") {
  Harness h(sync_config());
  CHECK(h.feed(tpdo(1, 0, kT0)) == Status::kWouldBlock);  // before any SYNC
  CHECK(h.dec.last_fault() == ce::Fault::kNoSync);
  CHECK(h.dec.stats().no_sync == 1);
  h.epoch(1, kT0, 1000, 1000);
  h.feed(sync_frame(2, kT0 + kP));
  CanFrame shortf = tpdo(1, 1100, kT0 + kP + 100);
  shortf.dlc = 3;
  CHECK(h.feed(shortf) == Status::kMalformed);
  CanFrame rtr = tpdo(1, 99999, kT0 + kP + 110);
  rtr.id |= CanFrame::kRtrFlag;
  CHECK(h.feed(rtr) == Status::kWouldBlock);
  CHECK(h.dec.last_fault() == ce::Fault::kIgnored);
  CanFrame ext = tpdo(1, 99999, kT0 + kP + 120);
  ext.id |= CanFrame::kExtendedFlag;
  h.feed(ext);
  CanFrame err;
  err.id = CanFrame::kErrorFlag | 0x040;
  err.dlc = 8;
  err.stamp_us = kT0 + kP + 130;
  h.feed(err);
  CHECK(h.dec.last_fault() == ce::Fault::kBusError);
  h.feed(tpdo(5, 12345, kT0 + kP + 140));  // other node
  CanFrame badhb = heartbeat(1, 0x42, kT0 + kP + 150);
  CHECK(h.feed(badhb) == Status::kMalformed);
  h.feed(tpdo(1, 1100, kT0 + kP + 200));
  h.feed(tpdo(2, 900, kT0 + kP + 400));
  REQUIRE(h.incs.size() == 1);
  CHECK(h.incs[0].left_rad == doctest::Approx(100 * kRadPerCount));
  const ce::EncoderStats& s = h.dec.stats();
  CHECK(s.wheel[0].malformed == 2);  // short TPDO + bad heartbeat byte
  CHECK(s.ignored == 3);
  CHECK(s.bus_errors == 1);
}

TEST_CASE("out-of-order SYNC by stamp (transport delivered an older SYNC late) is ignored") {
  ce::Config c = sync_config();
  c.sync_has_counter = false;
  Harness h(c);
  CanFrame s1;
  s1.id = 0x080;
  s1.stamp_us = kT0 + kP;
  h.feed(s1);
  CanFrame s0 = s1;
  s0.stamp_us = kT0;
  h.feed(s0);
  CHECK(h.dec.last_fault() == ce::Fault::kOutOfOrder);
  CHECK(h.dec.stats().sync_out_of_order == 1);
}

TEST_CASE("free-running pairing: window, duplicates and gaps by time") {
  ce::Config c = sync_config();
  c.pairing = ce::Pairing::kFreeRunning;
  c.expected_period_us = 20000;
  c.pair_window_us = 5000;
  Harness h(c);
  h.feed(tpdo(1, 1000, kT0));
  h.feed(tpdo(2, 1000, kT0 + 1000));
  CHECK(h.dec.stats().anchors == 1);
  h.feed(tpdo(1, 1100, kT0 + kP));
  CHECK(h.feed(tpdo(2, 900, kT0 + kP + 1500)) == Status::kOk);
  REQUIRE(h.incs.size() == 1);
  CHECK(h.incs[0].stamp_us == kT0 + kP + 1500);  // the newer of the two samples
  CHECK(h.incs[0].dt_s == doctest::Approx(0.0205));
  CHECK(h.incs[0].left_rad == doctest::Approx(100 * kRadPerCount));
  // duplicate (same counts 1 ms later)
  h.feed(tpdo(1, 1200, kT0 + 2 * kP));
  h.feed(tpdo(1, 1200, kT0 + 2 * kP + 1000));
  CHECK(h.dec.stats().wheel[0].duplicates == 1);
  h.feed(tpdo(2, 800, kT0 + 2 * kP + 1200));
  REQUIRE(h.incs.size() == 2);
  // right lost twice: a 60 ms gap counts 2 missing; left samples without partner are unpaired
  h.feed(tpdo(1, 1300, kT0 + 3 * kP));
  h.feed(tpdo(1, 1400, kT0 + 4 * kP));
  h.feed(tpdo(1, 1500, kT0 + 5 * kP));
  h.feed(tpdo(2, 500, kT0 + 5 * kP + 1000));
  REQUIRE(h.incs.size() == 3);
  h.check_counts(2, 300, 300);
  CHECK(h.dec.stats().wheel[1].missing == 2);
  CHECK(h.dec.stats().unpaired == 2);
  // samples too far apart never pair
  h.feed(tpdo(1, 1600, kT0 + 6 * kP));
  h.feed(tpdo(2, 400, kT0 + 6 * kP + 9000));
  CHECK(h.incs.size() == 3);
}

TEST_CASE("free-running: a pair sharing the last one's stamp is no increment of 0 s") {
  // Found by fuzz_can_encoder in SYNC mode (see "SYNC without counter"). A second pair at the
  // anchor's stamp is no increment; its rotation is not lost, the next pair measures from the
  // anchor.
  ce::Config f = sync_config();
  f.pairing = ce::Pairing::kFreeRunning;
  Harness g(f);
  g.feed(tpdo(1, 1000, kT0));
  g.feed(tpdo(2, 1000, kT0));
  g.feed(tpdo(1, 1001, kT0));  // other counts, or it would be a duplicate
  CHECK(g.feed(tpdo(2, 999, kT0)) == Status::kWouldBlock);
  CHECK(g.dec.stats().stamp_not_advanced == 1);
  CHECK(g.incs.empty());
  g.feed(tpdo(1, 1100, kT0 + kP));
  CHECK(g.feed(tpdo(2, 900, kT0 + kP + 100)) == Status::kOk);
  REQUIRE(g.incs.size() == 1);
  CHECK(g.incs[0].dt_s == doctest::Approx((kP + 100) * 1e-6));
  g.check_counts(0, 100, 100);
}

TEST_CASE("free-running with sequence bytes: duplicates, reordering and losses by counter") {
  ce::Config c = sync_config(true);
  c.pairing = ce::Pairing::kFreeRunning;
  Harness h(c);
  h.feed(tpdo(1, 1000, kT0, 0));
  h.feed(tpdo(2, 1000, kT0 + 500, 0));
  h.feed(tpdo(1, 1100, kT0 + kP, 1));
  h.feed(tpdo(1, 1100, kT0 + kP + 10, 1));  // duplicate
  h.feed(tpdo(2, 900, kT0 + kP + 500, 1));
  REQUIRE(h.incs.size() == 1);
  h.feed(tpdo(1, 1300, kT0 + 3 * kP, 3));      // seq 2 lost
  h.feed(tpdo(1, 1200, kT0 + 3 * kP + 5, 2));  // ... and arrives late
  h.feed(tpdo(2, 700, kT0 + 3 * kP + 500, 3));
  REQUIRE(h.incs.size() == 2);
  h.check_counts(1, 200, 200);
  CHECK(h.dec.stats().wheel[0].duplicates == 1);
  CHECK(h.dec.stats().wheel[0].out_of_order == 1);
  CHECK(h.dec.stats().wheel[0].missing == 1);
  CHECK(h.dec.stats().wheel[1].missing == 1);
}

TEST_CASE("reset() forgets samples but keeps the stats") {
  Harness h(sync_config());
  h.epoch(1, kT0, 1000, 1000);
  h.epoch(2, kT0 + kP, 1100, 900);
  REQUIRE(h.incs.size() == 1);
  h.dec.reset();
  h.epoch(3, kT0 + 2 * kP, 900000, 1);  // would be a jump without reset
  CHECK(h.incs.size() == 1);
  CHECK(h.dec.stats().wheel[0].jumps == 0);
  CHECK(h.dec.stats().increments == 1);
  h.epoch(4, kT0 + 3 * kP, 900100, 0);
  REQUIRE(h.incs.size() == 2);
  CHECK(h.incs[1].left_rad == doctest::Approx(100 * kRadPerCount));
}

TEST_CASE("sequence byte: a drive that skipped a SYNC is re-aligned after consistent mismatches") {
  Harness h(sync_config(true));
  h.epoch(1, kT0, 1000, 1000, 10, 20);
  h.epoch(2, kT0 + kP, 1100, 900, 11, 21);
  // The left drive never saw SYNC 3: it sends nothing in epoch 3, and from then on its
  // counter lags the SYNC count by one.
  h.feed(sync_frame(3, kT0 + 2 * kP));
  h.feed(tpdo(2, 800, kT0 + 2 * kP + 400, 22));
  h.epoch(4, kT0 + 3 * kP, 1300, 700, 12, 23);
  h.epoch(5, kT0 + 4 * kP, 1400, 600, 13, 24);
  CHECK(h.incs.size() == 1);
  CHECK(h.dec.stats().wheel[0].out_of_order == 2);
  h.epoch(6, kT0 + 5 * kP, 1500, 500, 14, 25);  // third consistent mismatch: re-align here
  CHECK(h.dec.stats().wheel[0].out_of_order == 3);
  CHECK(h.incs.size() == 1);  // the realigned sample only anchors
  CHECK(h.dec.stats().resyncs == 1);
  h.epoch(7, kT0 + 6 * kP, 1600, 400, 15, 26);
  REQUIRE(h.incs.size() == 2);
  h.check_counts(1, 100, 100);
  CHECK(h.incs[1].dt_s == doctest::Approx(0.02));
}
