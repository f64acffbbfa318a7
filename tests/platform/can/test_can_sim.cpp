// The simulated robot's encoders through the CAN emulator and the decoder: the decoded
// increments are the simulator's own encoder increments (SimTick::*_increment_rad).
#include <doctest/doctest.h>

#include <cmath>
#include <vector>

#include "can_encoder/encoder_decoder.hpp"
#include "emulators/can_encoder_emulator.hpp"
#include "sim/simulator.hpp"

using poleslam::hal::CanFrame;
using poleslam::hal::Status;
using poleslam::hal::WheelIncrement;
namespace ce = poleslam::drivers::can_encoder;
namespace em = poleslam::emulators;

TEST_CASE("sim -> CAN emulator -> decoder reproduces the simulator's wheel increments") {
  poleslam::sim::WorldConfig world = poleslam::sim::default_world();
  poleslam::sim::Simulator sim(world, 7);
  const double cpr = world.robot.encoder_counts_per_rev;
  const auto period_us = static_cast<uint64_t>(std::llround(world.robot.control_period_s * 1e6));

  em::CanEncoderEmulatorConfig ec;
  ec.left.counts_per_rev = cpr;
  ec.right.counts_per_rev = cpr;
  ec.right.direction = -1;
  ec.right.initial_counts = 0x00000100u;  // the right counter wraps below zero at once
  em::CanEncoderEmulator emu(ec);
  em::FaultSpec drop;
  drop.kind = em::InjectedFault::kDrop;
  drop.side = 1;
  drop.at_tick = 100;
  REQUIRE(emu.inject(drop) == Status::kOk);

  ce::Config dc;
  dc.left.counts_per_rev = cpr;
  dc.right.counts_per_rev = cpr;
  dc.right.direction = -1;
  dc.stale_timeout_us = static_cast<uint32_t>(5 * period_us);
  ce::EncoderDecoder dec(dc);

  std::vector<poleslam::sim::SimTick> ticks;
  std::vector<WheelIncrement> incs;
  poleslam::sim::SimTick t;
  CanFrame buf[em::CanEncoderEmulator::kMaxFramesPerStep];
  while (ticks.size() < 1500 && sim.next(&t)) {
    ticks.push_back(t);
    const size_t n =
        emu.step(em::sample_from_tick(t), buf, em::CanEncoderEmulator::kMaxFramesPerStep);
    for (size_t i = 0; i < n; ++i) {
      WheelIncrement w;
      if (dec.on_frame(buf[i], &w) == Status::kOk) incs.push_back(w);
    }
  }
  REQUIRE(ticks.size() == 1500);
  CHECK(incs.size() == ticks.size() - 1 - 1);  // first tick anchors, tick 100 lost
  CHECK(dec.stats().wheel[1].missing == 1);
  CHECK(dec.stats().wheel[1].wraps >= 1);
  double moved = 0;
  size_t j = 1;  // tick index the next increment starts after
  for (const WheelIncrement& w : incs) {
    double l = 0, r = 0;
    size_t k = j;
    for (; k < ticks.size() && ticks[k].stamp_us <= w.stamp_us; ++k) {
      l += ticks[k].left_increment_rad;
      r += ticks[k].right_increment_rad;
    }
    j = k;
    CHECK(w.left_rad == doctest::Approx(l).epsilon(1e-9).scale(1.0));
    CHECK(w.right_rad == doctest::Approx(r).epsilon(1e-9).scale(1.0));
    moved += std::fabs(w.left_rad);
  }
  CHECK(moved > 1.0);  // the robot actually drove
}
