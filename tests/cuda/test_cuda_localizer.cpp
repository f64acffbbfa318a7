// The localiser weighing on the GPU (cuda_backend::make_loc_weigher_cuda) against the CPU
// localiser: tracking with clutter and misses, and a global start over a 100-pole map. The
// weighing is the estimator's own function compiled without contraction, and everything else runs
// on the host in both, so particles and estimates are bit-identical at every step (no tolerance).
// Without a GPU every case is skipped (exit 77).
#include <doctest/doctest.h>

#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "cuda_backend/loc_weigher_cuda.hpp"
#include "estimator/localizer.hpp"
#include "fakes/loc_drive.hpp"
#include "parity.hpp"

using namespace poleslam;
using namespace poleslam::estimator;

namespace {

/// Runs both localisers over `data`; REQUIREs bit-identical particles, estimate and match count
/// after every update. @return the number of scans compared.
size_t compare(const FilterConfig& c, const std::vector<SiteLandmark>& map,
               const std::vector<test::Step>& data) {
  Localizer cpu;
  Localizer gpu(cuda_backend::make_loc_weigher_cuda());
  REQUIRE(cpu.init(c) == Status::kOk);
  const Status gs = gpu.init(c);
  INFO("GPU weigher: " << gpu.weigher_error());
  REQUIRE(gs == Status::kOk);
  CHECK(std::string(gpu.backend_name()) == "cuda");
  REQUIRE(cpu.set_map(map.data(), static_cast<int32_t>(map.size())) == Status::kOk);
  REQUIRE(gpu.set_map(map.data(), static_cast<int32_t>(map.size())) == Status::kOk);
  const size_t bytes = sizeof(LocParticle) * static_cast<size_t>(c.particles);
  REQUIRE(std::memcmp(cpu.particles(), gpu.particles(), bytes) == 0);
  for (size_t i = 0; i < data.size(); ++i) {
    INFO("scan " << i);
    REQUIRE(cpu.predict(data[i].wheels) == Status::kOk);
    REQUIRE(gpu.predict(data[i].wheels) == Status::kOk);
    REQUIRE(cpu.update(data[i].scan) == Status::kOk);
    const Status us = gpu.update(data[i].scan);
    INFO("GPU weigher: " << gpu.weigher_error());
    REQUIRE(us == Status::kOk);
    REQUIRE(std::memcmp(cpu.particles(), gpu.particles(), bytes) == 0);
    REQUIRE(std::memcmp(&cpu.estimate().pose, &gpu.estimate().pose, sizeof(Pose2)) == 0);
    REQUIRE(std::memcmp(cpu.estimate().cov, gpu.estimate().cov, sizeof cpu.estimate().cov) == 0);
    REQUIRE(cpu.state().matched_last == gpu.state().matched_last);
    REQUIRE(cpu.state().converged == gpu.state().converged);
  }
  CHECK(cpu.stats().resamples == gpu.stats().resamples);
  CHECK(cpu.stats().resamples > 0);
  return data.size();
}

}  // namespace

TEST_CASE("GPU localiser: tracking with clutter and misses, bit-identical to the CPU") {
  if (!test::gpu_available()) return;
  const auto map = test::grid_map(10, 3.0, 5, 0.6);
  test::Drive d;
  d.clutter_per_scan = 2;
  d.miss_prob = 0.15;
  const auto data = test::drive(d, map, 300, 4);
  const test::Step start = test::start_of(d);
  FilterConfig c = test::config_for(d, start, 5000);
  c.threads = 2;
  CHECK(compare(c, map, data) == 300);
}

TEST_CASE("GPU localiser: global start over 100 poles, 100,000 particles, bit-identical") {
  if (!test::gpu_available()) return;
  const auto map = test::grid_map(10, 3.0, 9, 1.5);
  test::Drive d;
  d.mount_x = d.mount_y = d.mount_yaw = 0.0;
  const auto data = test::drive(d, map, 120, 3);
  test::Step start{};
  FilterConfig c = test::config_for(d, start, 100000);
  c.localisation.global_start = true;
  c.threads = 4;
  CHECK(compare(c, map, data) == 120);
}

TEST_CASE("GPU localiser: a map larger than the capacity is refused before the GPU sees it") {
  if (!test::gpu_available()) return;
  const auto map = test::grid_map(5, 3.0, 1, 0.3);
  FilterConfig c;
  c.particles = 100;
  c.localisation.map_capacity = 10;
  Localizer gpu(cuda_backend::make_loc_weigher_cuda());
  REQUIRE(gpu.init(c) == Status::kOk);
  CHECK(gpu.set_map(map.data(), static_cast<int32_t>(map.size())) == Status::kCapacity);
  CHECK(gpu.localizer_stats().rejected_maps == 1);
  CHECK(std::string(gpu.weigher_error()).empty());
}
