// CUDA backend vs CPU backend on the same seed and inputs (bit for bit: tests/cuda/parity.hpp),
// GPU run-to-run determinism, and the error paths. Without a usable GPU every GPU case calls
// request_skip() and the executable reports SKIPPED (exit 77); the cases that need no GPU still
// run and must pass.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "bench_scenario.hpp"
#include "cuda_backend/particle_filter_cuda.hpp"
#include "estimator/angle.hpp"
#include "estimator/particle_filter_cpu.hpp"
#include "fakes/synthetic_world.hpp"
#include "parity.hpp"
#include "test_support.hpp"

using namespace poleslam::estimator;
using poleslam::cuda_backend::ParticleFilterCuda;
using poleslam::test::gpu_available;
using poleslam::test::Parity;
using poleslam::test::SyntheticWorld;

namespace {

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
  // Tighter than the thesis's constants, so that thesis mode resamples in these short runs.
  c.thesis.weight_sigma_bearing_rad = 0.02f;
  c.thesis.weight_sigma_range_m = 0.1f;
  return c;
}

std::vector<Particle> gpu_particles(const ParticleFilterCuda& g) {
  std::vector<Particle> out(static_cast<size_t>(g.config().particles));
  REQUIRE(g.download_particles(out.data(), g.config().particles) == Status::kOk);
  return out;
}

void check_exact(const Parity& p) {
  CHECK(p.first_particle == "");
  CHECK(p.first_ancestor == "");
  CHECK(p.first_estimate == "");
  CHECK(p.mean_m < poleslam::test::kCpuGpuMeanToleranceM);
  CHECK(p.heading_rad < poleslam::test::kCpuGpuMeanHeadingToleranceRad);
  CHECK(p.cov_rel < poleslam::test::kCpuGpuCovRelTolerance);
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

TEST_CASE("motion-only: every particle equals the CPU backend's bit for bit (wheels and twist)") {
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
    int differ = 0;
    for (int i = 0; i < c.particles; ++i) {
      differ += std::memcmp(&cpu.particles()[i].pose, &g[size_t(i)].pose, sizeof(Pose2)) != 0;
    }
    CHECK(differ == 0);
    // The noise really is per particle (the test could not pass with a shared draw).
    CHECK(std::fabs(g[0].pose.x_m - g[1].pose.x_m) > 1e-4f);
    Parity p;
    const Estimate ge = gpu.estimate();
    poleslam::test::compare_estimates(cpu.estimate(), ge, 0, &p);
    p.print("motion-only estimate");
    CHECK(p.mean_m < poleslam::test::kCpuGpuMeanToleranceM);
    CHECK(p.heading_rad < poleslam::test::kCpuGpuMeanHeadingToleranceRad);
    CHECK(p.cov_rel < poleslam::test::kCpuGpuCovRelTolerance);
    CHECK(ge.stamp_us == data.back().wheels.stamp_us);
    CHECK(gpu.stats().predictions == data.size());
  }
}

TEST_CASE("fastslam1: particles, ancestors, Neff and maps equal the CPU's at every step") {
  if (!gpu_available()) return;
  const FilterConfig c = make_config(Mode::kFastSlam1, 2500, 11);
  ParticleFilterCpu cpu;
  ParticleFilterCuda gpu;
  const Parity p = poleslam::test::run_parity(&cpu, &gpu, c, SyntheticWorld{}.generate(120, 5));
  p.print("fastslam1 synthetic");
  check_exact(p);
  CHECK(p.resamples > 0);  // the resampling kernels ran
  CHECK(gpu.stats().resamples == cpu.stats().resamples);
  CHECK(gpu.stats().updates == cpu.stats().updates);
  CHECK(gpu.estimate().landmark_count > 0);
  // The weights the GPU resampled from: the same relative weights, normalised by its own sum.
  std::vector<double> w(static_cast<size_t>(c.particles));
  REQUIRE(gpu.download_weights(w.data(), c.particles) == Status::kOk);
  double max_rel = 0.0;
  for (int i = 0; i < c.particles; ++i) {
    max_rel = std::max(
        max_rel, std::fabs(cpu.weights()[i] - w[size_t(i)]) / std::max(1e-300, cpu.weights()[i]));
  }
  CHECK(max_rel < 1e-12);
}

TEST_CASE("65,536 particles: both fastslam modes equal the CPU") {
  // A launch of 1,024 update blocks (the other cases run 40 or fewer), and the 128-a-block
  // variant under POLESLAM_CUDA_UPDATE=staged128 (device_quick.sh). 60 steps, particles
  // compared every 10 and at every resampling.
  if (!gpu_available()) return;
  for (const Mode mode : {Mode::kFastSlam1, Mode::kFastSlam2}) {
    const FilterConfig c = make_config(mode, 65536, 13);
    ParticleFilterCpu cpu;
    ParticleFilterCuda gpu;
    const Parity p =
        poleslam::test::run_parity(&cpu, &gpu, c, SyntheticWorld{}.generate(60, 5), 10);
    p.print(mode == Mode::kFastSlam1 ? "fastslam1 65536" : "fastslam2 65536");
    check_exact(p);
    CHECK(p.resamples > 0);
    CHECK(gpu.stats().resamples == cpu.stats().resamples);
  }
}

TEST_CASE("a resampling's gather done by motions, a download or a reset equals the CPU's copies") {
  if (!gpu_available()) return;
  // After a resampling the GPU (gather mode) only records the ancestors; the next kernel that
  // reads every particle does the copy. Usually that is the update; here motion-only steps
  // (predict + estimate), downloads and a reset come first. Copy mode (in place, as the CPU)
  // must give the same particles.
  for (const char* resample : {"gather", "copy"}) {
    CAPTURE(resample);
    REQUIRE(setenv("POLESLAM_CUDA_RESAMPLE", resample, 1) == 0);
    for (Mode mode : {Mode::kFastSlam1, Mode::kThesis, Mode::kFastSlam2}) {
      CAPTURE(static_cast<int>(mode));
      const FilterConfig c = make_config(mode, 3000, 29);
      ParticleFilterCpu cpu;
      ParticleFilterCuda gpu;
      REQUIRE(cpu.init(c) == Status::kOk);
      REQUIRE(gpu.init(c) == Status::kOk);
      const auto data = SyntheticWorld{}.generate(90, 8);
      Parity p;
      int after_resampling = 0;  // motion-only steps run right after a resampling
      for (size_t k = 0; k < data.size(); ++k) {
        const auto& s = data[k];
        REQUIRE(cpu.predict(s.wheels) == Status::kOk);
        poleslam::test::require_gpu_ok(gpu.predict(s.wheels), gpu, "predict", int(k));
        REQUIRE(cpu.update(s.scan) == Status::kOk);
        poleslam::test::require_gpu_ok(gpu.update(s.scan), gpu, "update", int(k));
        ++p.steps;
        if (!cpu.estimate().resampled) continue;
        ++p.resamples;
        // Every other resampling: a download while the gather is pending (read through), then
        // a motion-only step (the motion kernel gathers).
        if (p.resamples % 2 == 0) {
          poleslam::test::compare_particles(cpu, gpu, true, p.steps, &p);
        }
        // Motion-only steps (the poses move to the other store; the update takes them there):
        // one, or every third resampling two, the second one after a download.
        for (int m = 0; m < (p.resamples % 3 == 0 ? 2 : 1); ++m) {
          const TwistInput t{s.wheels.stamp_us + 1000u * (m + 1), 0.4f, 0.05f, 0.02f};
          REQUIRE(cpu.predict(t) == Status::kOk);
          poleslam::test::require_gpu_ok(gpu.predict(t), gpu, "predict (twist)", int(k));
          poleslam::test::compare_estimates(cpu.estimate(), gpu.estimate(), p.steps, &p);
          poleslam::test::compare_particles(cpu, gpu, false, p.steps, &p);
        }
        ++after_resampling;
      }
      // A reset right after a resampling (the stale landmark slots it keeps are the copies'),
      // the second time with the poses moved by a motion-only step first.
      REQUIRE(cpu.estimate().resampled == gpu.estimate().resampled);
      int reset_after_resampling = 0;
      for (size_t k = 0; k < data.size() && reset_after_resampling < 2; ++k) {
        REQUIRE(cpu.predict(data[k].wheels) == Status::kOk);
        REQUIRE(gpu.predict(data[k].wheels) == Status::kOk);
        REQUIRE(cpu.update(data[k].scan) == Status::kOk);
        REQUIRE(gpu.update(data[k].scan) == Status::kOk);
        if (!cpu.estimate().resampled) continue;
        if (reset_after_resampling == 1) {
          const TwistInput t{data[k].wheels.stamp_us + 1000u, 0.3f, -0.05f, 0.02f};
          REQUIRE(cpu.predict(t) == Status::kOk);
          REQUIRE(gpu.predict(t) == Status::kOk);
          poleslam::test::compare_estimates(cpu.estimate(), gpu.estimate(), int(k), &p);
        }
        REQUIRE(cpu.reset(Pose2{0.5f, -0.25f, 1.0f}) == Status::kOk);
        poleslam::test::require_gpu_ok(gpu.reset(Pose2{0.5f, -0.25f, 1.0f}), gpu, "reset", int(k));
        poleslam::test::compare_particles(cpu, gpu, false, int(k), &p);
        ++reset_after_resampling;
      }
      p.print(resample);
      check_exact(p);
      CHECK(after_resampling > 2);
      CHECK(reset_after_resampling == 2);
    }
  }
  REQUIRE(unsetenv("POLESLAM_CUDA_RESAMPLE") == 0);
}

TEST_CASE("fastslam2: particles, ancestors, Neff and maps equal the CPU's at every step") {
  if (!gpu_available()) return;
  // 2600 particles: the last block partial.
  const FilterConfig c = make_config(Mode::kFastSlam2, 2600, 17);
  ParticleFilterCpu cpu;
  ParticleFilterCuda gpu;
  const Parity p = poleslam::test::run_parity(&cpu, &gpu, c, SyntheticWorld{}.generate(120, 6));
  p.print("fastslam2 synthetic");
  check_exact(p);
  CHECK(p.resamples > 0);
  CHECK(gpu.stats().resamples == cpu.stats().resamples);
  CHECK(gpu.estimate().landmark_count > 0);
}

TEST_CASE("fastslam2: a long stretch without scans spreads the particles as the CPU does") {
  if (!gpu_available()) return;
  FilterConfig c = make_config(Mode::kFastSlam2, 3000, 19);
  // One start pose for all: FastSLAM 2.0 moves them without noise, so any spread at the end
  // comes from the diffusion after a long prior (MotionCovariance::prior_too_long).
  c.initial_sigma_xy_m = 0.0f;
  c.initial_sigma_theta_rad = 0.0f;
  ParticleFilterCpu cpu;
  ParticleFilterCuda gpu;
  REQUIRE(cpu.init(c) == Status::kOk);
  REQUIRE(gpu.init(c) == Status::kOk);
  for (int k = 0; k < 300; ++k) {  // a few metres of wheel travel, no update
    const WheelInput w{static_cast<uint64_t>(k) * 10000u, 0.05f, 0.06f};
    REQUIRE(cpu.predict(w) == Status::kOk);
    REQUIRE(gpu.predict(w) == Status::kOk);
  }
  const std::vector<Particle> g = gpu_particles(gpu);
  int differ = 0;
  float lo = g[0].pose.x_m;
  float hi = lo;
  for (int i = 0; i < c.particles; ++i) {
    differ += std::memcmp(&cpu.particles()[i].pose, &g[size_t(i)].pose, sizeof(Pose2)) != 0;
    lo = std::min(lo, g[size_t(i)].pose.x_m);
    hi = std::max(hi, g[size_t(i)].pose.x_m);
  }
  CHECK(differ == 0);
  CHECK(hi - lo > 1e-3f);
}

TEST_CASE("odometry calibration's uncertainty widens the motion noise on both backends alike") {
  if (!gpu_available()) return;
  for (Mode mode : {Mode::kFastSlam1, Mode::kFastSlam2}) {
    CAPTURE(static_cast<int>(mode));
    FilterConfig c = make_config(mode, 2048, 23);
    c.odometry.prior_rel = 0.04f;  // the noise then changes with every input
    ParticleFilterCpu cpu;
    ParticleFilterCuda gpu;
    const Parity p = poleslam::test::run_parity(&cpu, &gpu, c, SyntheticWorld{}.generate(120, 7));
    p.print(mode == Mode::kFastSlam1 ? "calibration prior, fastslam1"
                                     : "calibration prior, fastslam2");
    check_exact(p);
  }
}

TEST_CASE("thesis: particles, ancestors (multinomial draws) and Neff equal the CPU's") {
  if (!gpu_available()) return;
  // 3000 particles: 12 blocks, the last one partial.
  const FilterConfig c = make_config(Mode::kThesis, 3000, 13);
  ParticleFilterCpu cpu;
  ParticleFilterCuda gpu;
  const Parity p = poleslam::test::run_parity(&cpu, &gpu, c, SyntheticWorld{}.generate(120, 9));
  p.print("thesis synthetic");
  check_exact(p);
  CHECK(p.resamples > 0);
  CHECK(gpu.stats().resamples == cpu.stats().resamples);
}

TEST_CASE("ring of 30 poles, 20 slots: full maps (map-full policy) equal the CPU's") {
  if (!gpu_available()) return;
  // More poles than slots, so the maps fill and the policy evicts (on the bench's ring of 20
  // poles, which fill the 20 slots exactly, the CPU backend now neither drops nor evicts: an
  // H100 run of 2026-12-25 failed the last check there; 30 poles: 23,552 evictions on the CPU).
  const poleslam::bench::Scenario sc = poleslam::bench::make_ring_scenario(40, 8, 30);
  FilterConfig c = make_config(Mode::kFastSlam1, 1024, 1);
  c.initial_pose = sc.start;
  c.initial_sigma_xy_m = 0.0f;
  c.initial_sigma_theta_rad = 0.0f;
  ParticleFilterCpu cpu;
  ParticleFilterCuda gpu;
  const Parity p = poleslam::test::run_parity(&cpu, &gpu, c, sc.steps, 10);
  p.print("ring scenario");
  check_exact(p);
  CHECK(gpu.estimate().landmark_count == cpu.estimate().landmark_count);
  CHECK(gpu.stats().map_full_drops == cpu.stats().map_full_drops);
  CHECK(gpu.stats().map_full_evictions == cpu.stats().map_full_evictions);
  CHECK(cpu.stats().map_full_drops + cpu.stats().map_full_evictions > 0);
}

TEST_CASE("GPU runs are bitwise repeatable; another seed differs") {
  if (!gpu_available()) return;
  for (Mode mode : {Mode::kFastSlam1, Mode::kThesis, Mode::kFastSlam2}) {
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
    const auto data = SyntheticWorld{}.generate(120, 4);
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
    // Resampling runs in every mode (the scans, the copy plan and the gathers too).
    CHECK(a.stats().resamples > 0);
    CHECK(a.stats().resamples == b.stats().resamples);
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
  Parity d;
  poleslam::test::compare_estimates(cpu.estimate(), f.estimate(), 0, &d);
  CHECK(d.mean_m < poleslam::test::kCpuGpuMeanToleranceM);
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
