// Proves the "no allocation after init" contract: global operator new (every form) and, outside
// sanitizer builds, malloc/calloc/realloc are replaced by counting versions; 1,000 steps after
// init must not call any of them.
#include <doctest/doctest.h>

#include <vector>

#include "estimator/localizer.hpp"
#include "estimator/particle_filter_cpu.hpp"
#include "fakes/counting_allocator.hpp"
#include "fakes/synthetic_world.hpp"

using namespace poleslam::estimator;

TEST_CASE("no allocation in 1,000 steps after init (both modes, 1 and 2 threads)") {
  poleslam::test::SyntheticWorld w;
  const auto data = w.generate(1000, 7);  // generated before counting starts
  for (Mode mode : {Mode::kFastSlam1, Mode::kThesis}) {
    for (int threads : {1, 2}) {
      ParticleFilterCpu f;
      FilterConfig c;
      c.mode = mode;
      c.particles = 512;
      c.threads = threads;
      REQUIRE(f.init(c) == Status::kOk);
      g_allocations = 0;
      g_counting = true;
      int ok = 0;
      for (const auto& s : data) {
        ok += f.predict(s.wheels) == Status::kOk;
        ok += f.update(s.scan) == Status::kOk;
      }
      (void)f.reset(Pose2{});
      g_counting = false;
      CHECK(ok == 2000);
      CHECK(g_allocations.load() == 0);
      CHECK(f.stats().resamples == 0);  // reset() cleared stats; allocation count is the point
    }
  }
}

TEST_CASE("localizer: no allocation after init (steps, set_map, resets, 1 and 2 threads)") {
  poleslam::test::SyntheticWorld w;
  const auto data = w.generate(1000, 7);
  std::vector<SiteLandmark> map;
  for (const auto& l : w.landmarks) {
    SiteLandmark s;
    s.x_m = static_cast<float>(l.first);
    s.y_m = static_cast<float>(l.second);
    s.cov_xx = s.cov_yy = 1e-4f;
    map.push_back(s);
  }
  for (bool global : {false, true}) {
    for (int threads : {1, 2}) {
      Localizer f;
      FilterConfig c;
      c.particles = 512;
      c.threads = threads;
      c.localisation.global_start = global;
      REQUIRE(f.init(c) == Status::kOk);
      g_allocations = 0;
      g_counting = true;
      int ok = f.set_map(map.data(), static_cast<int32_t>(map.size())) == Status::kOk;
      for (const auto& s : data) {
        ok += f.predict(s.wheels) == Status::kOk;
        ok += f.update(s.scan) == Status::kOk;
      }
      ok += f.reset_global() == Status::kOk;
      ok += f.reset(Pose2{}) == Status::kOk;
      g_counting = false;
      CHECK(ok == 2003);
      CHECK(g_allocations.load() == 0);
      CHECK(f.stats().updates == 1000);
    }
  }
}

TEST_CASE("the counter itself works (so the zero above means something)") {
  CHECK(counting_allocator_sees_new());
}
