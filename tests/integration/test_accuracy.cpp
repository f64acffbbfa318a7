// The product's accuracy contract on the default world (issue: 1,000 particles, seeds 1-5):
// fastslam1 pose RMSE <= 3 cm, map RMSE <= 3 cm, every pole found, <= 1 spurious landmark;
// thesis mode pose RMSE <= 10 cm (the thesis's own figure).
#include <doctest/doctest.h>

#include "sim_run.hpp"

using namespace poleslam;

namespace {
#if defined(__SANITIZE_ADDRESS__)
// Sanitizer builds run ~20x slower: one seed still exercises the whole pipeline under ASan.
const uint64_t kSeeds[] = {1};
#else
const uint64_t kSeeds[] = {1, 2, 3, 4, 5};
#endif
}  // namespace

TEST_CASE("fastslam1 on the default world meets the accuracy contract") {
  const sim::WorldConfig world = sim::default_world();
  for (uint64_t seed : kSeeds) {
    const test::SimOutcome r = test::run_sim(world, estimator::Mode::kFastSlam1, 1000, seed);
    INFO("seed " << seed << ": pose RMSE " << r.trajectory.pose_rmse_m << " map RMSE "
                 << r.map.map_rmse_m << " found " << r.map.landmarks_found << "/"
                 << r.map.landmarks_true << " spurious " << r.map.landmarks_spurious);
    CHECK(r.trajectory.count > 1000);
    CHECK(r.trajectory.pose_rmse_m <= 0.03);
    CHECK(r.map.map_rmse_m <= 0.03);
    CHECK(r.map.landmarks_found == r.map.landmarks_true);
    CHECK(r.map.landmarks_spurious <= 1);
  }
}

TEST_CASE("thesis mode on the default world stays within the thesis's 10 cm") {
  const sim::WorldConfig world = sim::default_world();
  for (uint64_t seed : kSeeds) {
    const test::SimOutcome r = test::run_sim(world, estimator::Mode::kThesis, 1000, seed);
    INFO("seed " << seed << ": pose RMSE " << r.trajectory.pose_rmse_m);
    CHECK(r.trajectory.count > 1000);
    CHECK(r.trajectory.pose_rmse_m <= 0.10);
  }
}

TEST_CASE("dead reckoning alone is clearly worse (the filter is doing the work)") {
  // GIVEN the same world with a filter that never sees a pole (max range below any pole)
  sim::WorldConfig world = sim::default_world();
  world.lidar.max_range_m = 0.3;
  const test::SimOutcome r = test::run_sim(world, estimator::Mode::kFastSlam1, 200, 1);
  MESSAGE("odometry-only pose RMSE " << r.trajectory.pose_rmse_m << " m");
  CHECK(r.trajectory.pose_rmse_m > 0.05);
}
