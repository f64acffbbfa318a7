// CUDA backend vs CPU backend on the same seed and inputs, GPU run-to-run determinism, and the
// error paths. Without a usable GPU every GPU case calls request_skip() and the executable
// reports SKIPPED (exit 77); the cases that need no GPU still run and must pass.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "bench_scenario.hpp"
#include "cuda_backend/particle_filter_cuda.hpp"
#include "estimator/angle.hpp"
#include "estimator/particle_filter_cpu.hpp"
#include "fakes/synthetic_world.hpp"
#include "test_support.hpp"

using namespace poleslam::estimator;
using poleslam::cuda_backend::ParticleFilterCuda;
using poleslam::test::SyntheticWorld;

namespace {

// ---------------------------------------------------------------------------------------------
// Named tolerances. Both backends run the same per-particle functions with the same Philox
// draws, IEEE arithmetic without contraction (host -ffp-contract=off, device --fmad=false) and
// the same step order; what differs is the libm: CUDA's cosf/sinf/logf/atan2f/acosf/exp and
// glibc's differ by a few ulp, and the reductions sum in a different (fixed) order.
// ---------------------------------------------------------------------------------------------

/// Per-particle position after motion-only steps. One float ulp at 10 m is 1e-6 m; a few ulp
/// of libm difference per step in the noise and the arc, over 50 steps as a random walk, stays
/// below 1e-5 m. 1e-4 m leaves a 10x margin and is still 200x below the motion noise per step.
constexpr double kCpuGpuPoseToleranceM = 1e-4;
/// Same for the heading: ulp of pi is 2.4e-7 rad.
constexpr double kCpuGpuHeadingToleranceRad = 1e-5;
/// Weighted mean pose with measurement updates (fastslam1). The per-particle differences above
/// enter the EKF innovations and the weights at the 1e-6 relative level; the mean moves by
/// far less than 1e-4 m unless an association decision flips (a distance within 1e-6 of a
/// gate), which then moves one particle of M. 1e-3 m is 1/20 of the sensor's range sigma.
constexpr double kCpuGpuEstimateToleranceM = 1e-3;
constexpr double kCpuGpuEstimateHeadingToleranceRad = 1e-3;
/// Thesis mode weighs by acos of a cosine near 1, which amplifies ulp differences (acos'(1) is
/// infinite): log weights differ at the 1e-3 level, so multinomial draws near a CDF boundary
/// can pick a neighbouring particle. The mean then differs by particle spread / M per flip.
constexpr double kCpuGpuThesisEstimateToleranceM = 1e-2;
/// Neff = 1 / sum w^2 from weights whose logs differ by ~1e-5 (fastslam1): relative 1e-3.
constexpr double kCpuGpuNeffRelTolerance = 1e-3;
constexpr double kCpuGpuThesisNeffRelTolerance = 5e-2;
/// Published landmarks of the best particle (fastslam1): EKF means of the same observations.
constexpr double kCpuGpuLandmarkToleranceM = 1e-3;
/// Particles allowed to differ grossly after updates (an association flip or a resampling
/// boundary draw changes one particle's history): 1% of M.
constexpr double kMaxDivergentParticleFraction = 0.01;

bool gpu_available() {
  std::string why;
  if (poleslam::cuda_backend::cuda_device_available(&why)) return true;
  static std::string reason;
  reason = "no usable CUDA device: " + why;
  poleslam::test::request_skip(reason.c_str());
  return false;
}

FilterConfig make_config(Mode mode, int particles, uint64_t seed) {
  FilterConfig c;
  c.mode = mode;
  c.particles = particles;
  c.threads = 2;
  c.seed = seed;
  c.motion.wheel_rel_sigma = 0.02f;
  c.sensor.sigma_range_m = 0.02f;
  c.sensor.sigma_bearing_rad = 0.008f;
  c.initial_sigma_xy_m = 0.02f;
  c.initial_sigma_theta_rad = 0.01f;
  return c;
}

struct Diff {
  double pose_m = 0.0;
  double heading_rad = 0.0;
  double neff_rel = 0.0;
  double cov_rel = 0.0;
  double landmark_m = 0.0;
  int landmark_count_mismatch = 0;
  int resample_mismatch = 0;
};

void accumulate_diff(const Estimate& a, const Estimate& b, Diff* d) {
  d->pose_m = std::max(
      d->pose_m, std::hypot(double(a.pose.x_m) - b.pose.x_m, double(a.pose.y_m) - b.pose.y_m));
  d->heading_rad = std::max(
      d->heading_rad, std::fabs(wrap_angle(double(a.pose.theta_rad) - double(b.pose.theta_rad))));
  d->neff_rel = std::max(d->neff_rel, std::fabs(a.neff - b.neff) / a.neff);
  const double scale = std::max(1e-12, std::fabs(a.cov[0][0]) + std::fabs(a.cov[1][1]));
  for (int r = 0; r < 2; ++r) {
    for (int c = 0; c < 2; ++c) {
      d->cov_rel = std::max(d->cov_rel, std::fabs(a.cov[r][c] - b.cov[r][c]) / scale);
    }
  }
  if (a.landmark_count != b.landmark_count) {
    d->landmark_count_mismatch++;
  } else {
    for (int k = 0; k < a.landmark_count; ++k) {
      d->landmark_m = std::max(d->landmark_m, std::hypot(double(a.map[k].x_m) - b.map[k].x_m,
                                                         double(a.map[k].y_m) - b.map[k].y_m));
    }
  }
  if (a.resampled != b.resampled) d->resample_mismatch++;
}

std::vector<Particle> gpu_particles(const ParticleFilterCuda& g) {
  std::vector<Particle> out(static_cast<size_t>(g.config().particles));
  REQUIRE(g.download_particles(out.data(), g.config().particles) == Status::kOk);
  return out;
}

void print_diff(const char* what, const Diff& d) {
  MESSAGE(what << ": max |pose| " << d.pose_m << " m, |heading| " << d.heading_rad
               << " rad, neff rel " << d.neff_rel << ", cov rel " << d.cov_rel << ", landmark "
               << d.landmark_m << " m, count mismatches " << d.landmark_count_mismatch
               << ", resample mismatches " << d.resample_mismatch);
}

}  // namespace

TEST_CASE("no-GPU error paths: bad config, steps before init, names") {
  ParticleFilterCuda f;
  CHECK(std::string(f.backend_name()) == "cuda");
  CHECK(std::string(f.last_error()).empty());
  CHECK(f.predict(WheelInput{0, 0.1f, 0.1f}) == Status::kNotInitialized);
  CHECK(f.predict(TwistInput{0, 0.1f, 0.0f, 0.1f}) == Status::kNotInitialized);
  Scan s{};
  CHECK(f.update(s) == Status::kNotInitialized);
  CHECK(f.reset(Pose2{}) == Status::kNotInitialized);
  Particle p{};
  CHECK(f.download_particles(&p, 1) == Status::kNotInitialized);
  FilterConfig bad = make_config(Mode::kFastSlam1, 0, 1);
  CHECK(f.init(bad) == Status::kInvalidArgument);
  bad.particles = 100;
  bad.sensor.sigma_range_m = std::numeric_limits<float>::quiet_NaN();
  CHECK(f.init(bad) == Status::kInvalidArgument);
  CHECK(f.predict(WheelInput{0, 0.1f, 0.1f}) == Status::kNotInitialized);
}

TEST_CASE("motion-only: every particle matches the CPU backend (wheels and twist)") {
  if (!gpu_available()) return;
  for (Mode mode : {Mode::kFastSlam1, Mode::kThesis}) {
    CAPTURE(static_cast<int>(mode));
    const FilterConfig c = make_config(mode, 5000, 7);  // not a multiple of the block sizes
    ParticleFilterCpu cpu;
    ParticleFilterCuda gpu;
    REQUIRE(cpu.init(c) == Status::kOk);
    REQUIRE(gpu.init(c) == Status::kOk);
    const auto data = SyntheticWorld{}.generate(50, 3);
    for (size_t i = 0; i < data.size(); ++i) {
      if (i % 2 == 0) {
        REQUIRE(cpu.predict(data[i].wheels) == Status::kOk);
        REQUIRE(gpu.predict(data[i].wheels) == Status::kOk);
      } else {
        const TwistInput t{data[i].wheels.stamp_us, 0.5f, 0.125f, 0.1f};
        REQUIRE(cpu.predict(t) == Status::kOk);
        REQUIRE(gpu.predict(t) == Status::kOk);
      }
    }
    const std::vector<Particle> g = gpu_particles(gpu);
    double max_d = 0.0;
    double max_t = 0.0;
    for (int i = 0; i < c.particles; ++i) {
      const Pose2& a = cpu.particles()[i].pose;
      const Pose2& b = g[static_cast<size_t>(i)].pose;
      max_d = std::max(max_d, std::hypot(double(a.x_m) - b.x_m, double(a.y_m) - b.y_m));
      max_t = std::max(max_t, std::fabs(wrap_angle(double(a.theta_rad) - b.theta_rad)));
    }
    MESSAGE("motion-only max per-particle difference " << max_d << " m, " << max_t << " rad");
    CHECK(max_d < kCpuGpuPoseToleranceM);
    CHECK(max_t < kCpuGpuHeadingToleranceRad);
    // The noise really is per particle (the test could not pass with a shared draw).
    CHECK(std::fabs(g[0].pose.x_m - g[1].pose.x_m) > 1e-4f);
    Diff d;
    const Estimate ge = gpu.estimate();
    accumulate_diff(cpu.estimate(), ge, &d);
    print_diff("motion-only estimate", d);
    CHECK(d.pose_m < kCpuGpuPoseToleranceM);
    CHECK(d.heading_rad < kCpuGpuHeadingToleranceRad);
    CHECK(d.cov_rel < 1e-3);
    CHECK(ge.stamp_us == data.back().wheels.stamp_us);
    CHECK(gpu.stats().predictions == data.size());
  }
}

// Initialises both backends with `c`, runs the same steps (wheels, then scan) through them and
// sums the per-step differences of their estimates.
template <typename Steps>
Diff run_both(ParticleFilterCpu* cpu, ParticleFilterCuda* gpu, const FilterConfig& c,
              const Steps& steps) {
  REQUIRE(cpu->init(c) == Status::kOk);
  REQUIRE(gpu->init(c) == Status::kOk);
  Diff d;
  for (const auto& s : steps) {
    REQUIRE(cpu->predict(s.wheels) == Status::kOk);
    REQUIRE(gpu->predict(s.wheels) == Status::kOk);
    REQUIRE(cpu->update(s.scan) == Status::kOk);
    REQUIRE(gpu->update(s.scan) == Status::kOk);
    accumulate_diff(cpu->estimate(), gpu->estimate(), &d);
  }
  return d;
}

TEST_CASE("fastslam1: per-step estimate, Neff, map and particles match the CPU backend") {
  if (!gpu_available()) return;
  const FilterConfig c = make_config(Mode::kFastSlam1, 2500, 11);
  ParticleFilterCpu cpu;
  ParticleFilterCuda gpu;
  const Diff d = run_both(&cpu, &gpu, c, SyntheticWorld{}.generate(120, 5));
  print_diff("fastslam1 per-step", d);
  CHECK(d.pose_m < kCpuGpuEstimateToleranceM);
  CHECK(d.heading_rad < kCpuGpuEstimateHeadingToleranceRad);
  CHECK(d.neff_rel < kCpuGpuNeffRelTolerance);
  CHECK(d.landmark_m < kCpuGpuLandmarkToleranceM);
  CHECK(d.landmark_count_mismatch == 0);
  CHECK(d.resample_mismatch == 0);
  CHECK(gpu.stats().resamples == cpu.stats().resamples);
  CHECK(gpu.stats().resamples > 0);  // the resampling kernels ran
  CHECK(gpu.stats().updates == cpu.stats().updates);
  CHECK(gpu.estimate().landmark_count > 0);
  // Particle by particle (same sources after each systematic resampling).
  const std::vector<Particle> g = gpu_particles(gpu);
  std::vector<double> w(static_cast<size_t>(c.particles));
  REQUIRE(gpu.download_weights(w.data(), c.particles) == Status::kOk);
  int divergent = 0;
  double max_close = 0.0;
  double max_w_rel = 0.0;
  for (int i = 0; i < c.particles; ++i) {
    const Particle& a = cpu.particles()[i];
    const Particle& b = g[static_cast<size_t>(i)];
    const double dp = std::hypot(double(a.pose.x_m) - b.pose.x_m, double(a.pose.y_m) - b.pose.y_m);
    if (dp > kCpuGpuEstimateToleranceM || a.n != b.n) {
      ++divergent;
      continue;
    }
    max_close = std::max(max_close, dp);
    max_w_rel = std::max(max_w_rel, std::fabs(cpu.weights()[i] - w[static_cast<size_t>(i)]) /
                                        std::max(1e-300, cpu.weights()[i]));
  }
  MESSAGE("fastslam1 particles: divergent " << divergent << " of " << c.particles
                                            << ", max close difference " << max_close
                                            << " m, max weight rel " << max_w_rel);
  CHECK(divergent <= kMaxDivergentParticleFraction * c.particles);
  CHECK(max_close < kCpuGpuEstimateToleranceM);
  CHECK(max_w_rel < kCpuGpuNeffRelTolerance * 10);
}

TEST_CASE("thesis: per-step estimate and Neff match the CPU backend (sum-tree resampling)") {
  if (!gpu_available()) return;
  // 3000 particles: the sum tree has 4096 leaves, so four tree blocks plus the top levels.
  const FilterConfig c = make_config(Mode::kThesis, 3000, 13);
  ParticleFilterCpu cpu;
  ParticleFilterCuda gpu;
  const Diff d = run_both(&cpu, &gpu, c, SyntheticWorld{}.generate(120, 9));
  print_diff("thesis per-step", d);
  CHECK(d.pose_m < kCpuGpuThesisEstimateToleranceM);
  CHECK(d.neff_rel < kCpuGpuThesisNeffRelTolerance);
  CHECK(gpu.stats().resamples > 0);
  CHECK(d.resample_mismatch <= 2);
  CHECK(gpu.stats().resamples + 2 >= cpu.stats().resamples);
  CHECK(cpu.stats().resamples + 2 >= gpu.stats().resamples);
}

TEST_CASE("bench ring scenario: full maps (map-full policy) match the CPU backend") {
  if (!gpu_available()) return;
  const poleslam::bench::Scenario sc = poleslam::bench::make_ring_scenario(40);
  FilterConfig c = make_config(Mode::kFastSlam1, 1024, 1);
  c.initial_pose = sc.start;
  c.initial_sigma_xy_m = 0.0f;
  c.initial_sigma_theta_rad = 0.0f;
  ParticleFilterCpu cpu;
  ParticleFilterCuda gpu;
  const Diff d = run_both(&cpu, &gpu, c, sc.steps);
  print_diff("ring scenario per-step", d);
  CHECK(d.pose_m < kCpuGpuEstimateToleranceM);
  CHECK(d.neff_rel < kCpuGpuNeffRelTolerance);
  CHECK(d.landmark_m < kCpuGpuLandmarkToleranceM);
  CHECK(d.landmark_count_mismatch == 0);
  CHECK(gpu.estimate().landmark_count == cpu.estimate().landmark_count);
  CHECK(gpu.stats().map_full_drops + gpu.stats().map_full_evictions ==
        cpu.stats().map_full_drops + cpu.stats().map_full_evictions);
}

TEST_CASE("GPU runs are bitwise repeatable; another seed differs") {
  if (!gpu_available()) return;
  for (Mode mode : {Mode::kFastSlam1, Mode::kThesis}) {
    CAPTURE(static_cast<int>(mode));
    const FilterConfig c = make_config(mode, 20000, 21);
    ParticleFilterCuda a;
    ParticleFilterCuda b;
    ParticleFilterCuda other;
    REQUIRE(a.init(c) == Status::kOk);
    REQUIRE(b.init(c) == Status::kOk);
    FilterConfig c2 = c;
    c2.seed = 22;
    REQUIRE(other.init(c2) == Status::kOk);
    const auto data = SyntheticWorld{}.generate(60, 4);
    bool same_estimates = true;
    for (const auto& s : data) {
      for (ParticleFilterCuda* f : {&a, &b, &other}) {
        REQUIRE(f->predict(s.wheels) == Status::kOk);
        REQUIRE(f->update(s.scan) == Status::kOk);
      }
      const Estimate& ea = a.estimate();
      const Estimate& eb = b.estimate();
      same_estimates = same_estimates && std::memcmp(&ea.pose, &eb.pose, sizeof(ea.pose)) == 0 &&
                       std::memcmp(ea.cov, eb.cov, sizeof(ea.cov)) == 0 && ea.neff == eb.neff &&
                       ea.best_particle == eb.best_particle && ea.resampled == eb.resampled;
    }
    CHECK(same_estimates);
    CHECK(a.stats().resamples > 0);
    const std::vector<Particle> pa = gpu_particles(a);
    const std::vector<Particle> pb = gpu_particles(b);
    const std::vector<Particle> po = gpu_particles(other);
    CHECK(std::memcmp(pa.data(), pb.data(), sizeof(Particle) * pa.size()) == 0);
    CHECK(std::memcmp(pa.data(), po.data(), sizeof(Particle) * pa.size()) != 0);
  }
}

TEST_CASE("GPU bad input is rejected and counted; reset and re-init work") {
  if (!gpu_available()) return;
  ParticleFilterCuda f;
  const FilterConfig c = make_config(Mode::kFastSlam1, 777, 3);
  REQUIRE(f.init(c) == Status::kOk);
  CHECK(std::string(f.last_error()).empty());
  const Estimate before = f.estimate();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  CHECK(f.predict(WheelInput{0, nan, 1.0f}) == Status::kInvalidArgument);
  CHECK(f.predict(WheelInput{0, 2000.0f, 1.0f}) == Status::kInvalidArgument);
  CHECK(f.predict(TwistInput{0, 0.5f, 0.1f, -0.1f}) == Status::kInvalidArgument);
  CHECK(f.predict(TwistInput{0, nan, 0.1f, 0.1f}) == Status::kInvalidArgument);
  Scan bad{};
  bad.count = -1;
  CHECK(f.update(bad) == Status::kInvalidArgument);
  CHECK(f.stats().rejected_inputs == 5);
  CHECK(std::memcmp(&before.pose, &f.estimate().pose, sizeof(Pose2)) == 0);
  Scan s{};
  s.count = 3;
  s.obs[0] = Observation{2.0f, 0.1f, -1};
  s.obs[1] = Observation{nan, 0.1f, -1};
  s.obs[2] = Observation{500.0f, 0.1f, -1};
  CHECK(f.update(s) == Status::kOk);
  CHECK(f.stats().rejected_observations == 2);
  Particle p{};
  CHECK(f.download_particles(&p, c.particles + 1) == Status::kInvalidArgument);
  CHECK(f.download_particles(nullptr, 1) == Status::kInvalidArgument);
  // reset: every particle back at the pose (zero spread here would hide nothing: use spread).
  CHECK(f.reset(Pose2{1.0f, 2.0f, nan}) == Status::kInvalidArgument);
  REQUIRE(f.reset(Pose2{1.0f, 2.0f, 3.0f}) == Status::kOk);
  ParticleFilterCpu cpu;
  FilterConfig cc = c;
  REQUIRE(cpu.init(cc) == Status::kOk);
  REQUIRE(cpu.reset(Pose2{1.0f, 2.0f, 3.0f}) == Status::kOk);
  Diff d;
  accumulate_diff(cpu.estimate(), f.estimate(), &d);
  CHECK(d.pose_m < kCpuGpuPoseToleranceM);
  CHECK(f.estimate().landmark_count == 0);
  CHECK(f.stats().updates == 0);
  // Re-init with another size and mode reuses nothing stale.
  REQUIRE(f.init(make_config(Mode::kThesis, 64, 5)) == Status::kOk);
  const auto data = SyntheticWorld{}.generate(20, 1);
  for (const auto& st : data) {
    REQUIRE(f.predict(st.wheels) == Status::kOk);
    REQUIRE(f.update(st.scan) == Status::kOk);
  }
  CHECK(std::isfinite(f.estimate().pose.x_m));
  CHECK(f.estimate().neff >= 1.0);
  CHECK(f.estimate().neff <= 64.0);
  CHECK(std::string(f.last_error()).empty());
}
