// The runtime's loop allocates nothing after construction (with the CPU filter, both motion
// policies, odometry-only steps and raw-scan extraction).
#include <doctest/doctest.h>

#include "estimator/particle_filter_cpu.hpp"
#include "fakes/counting_allocator.hpp"
#include "fakes/synthetic_world.hpp"
#include "runtime/runtime.hpp"
#include "units/angle.hpp"

using namespace poleslam;

namespace {
struct CountingSink final : runtime::Sink {
  void on_published(const runtime::Published& p) override { count += p.estimate != nullptr; }
  long count = 0;
};
}  // namespace

TEST_CASE("no allocation in 2,000 runtime steps") {
  test::SyntheticWorld w;
  const auto data = w.generate(1000, 11);  // before counting
  hal::ScanFrame frame{};                  // a raw scan with no pole
  frame.beam_count = 361;
  frame.start_angle_rad = -units::kHalfPiF;
  frame.step_rad = 0.5f * units::kDegToRadF;
  for (int i = 0; i < frame.beam_count; ++i) {
    frame.range_m[i] = 5.0f;
    frame.flags[i] = hal::kBeamValid;
  }
  for (runtime::MotionPolicy policy :
       {runtime::MotionPolicy::kPerScan, runtime::MotionPolicy::kPerInput}) {
    estimator::ParticleFilterCpu f;
    estimator::FilterConfig c;
    c.particles = 256;
    REQUIRE(f.init(c) == estimator::Status::kOk);
    runtime::RuntimeConfig rc;
    rc.motion = policy;
    rc.odometry_only_after_us = 150000;
    CountingSink sink;
    runtime::Runtime rt(&f, rc, &sink);
    g_allocations = 0;
    g_counting = true;
    for (size_t i = 0; i < data.size(); ++i) {
      const auto& s = data[i];
      rt.on_wheels(s.wheels.stamp_us, s.wheels.left_rad, s.wheels.right_rad);
      if (i % 10 == 9) {
        rt.on_tick(s.wheels.stamp_us + 200000);  // scans stopped for a moment
      } else if (i % 10 == 5) {
        rt.on_raw_scan(frame, s.scan.stamp_us);
      } else {
        rt.on_scan(s.scan);
      }
    }
    g_counting = false;
    CHECK(g_allocations.load() == 0);
    CHECK(rt.stats().odometry_only_steps > 0);
    CHECK(rt.stats().raw_scans == 100);
    CHECK(sink.count > 900);
  }
}

TEST_CASE("the counter itself works (so the zero above means something)") {
  CHECK(counting_allocator_sees_new());
}
