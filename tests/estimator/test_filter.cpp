// The CPU filter end to end on a synthetic world: accuracy, determinism, threads, bad input.
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "estimator/angle.hpp"
#include "estimator/odometry_calibration.hpp"
#include "estimator/particle_filter_cpu.hpp"
#include "estimator/particle_steps.hpp"
#include "fakes/synthetic_world.hpp"

using namespace poleslam::estimator;
using poleslam::test::SyntheticWorld;

namespace {

FilterConfig base_config(Mode mode, int particles, int threads, uint64_t seed) {
  FilterConfig c;
  c.mode = mode;
  c.particles = particles;
  c.threads = threads;
  c.seed = seed;
  c.geometry.wheel_radius_m = 0.10f;
  c.geometry.track_width_m = 0.53f;
  // The synthetic world's wheels slip 1 % per step, proportional to the rotation: the
  // proportional model at twice that, no random walk (the sensor sigmas are twice its noise too).
  c.motion.wheel_rel_sigma = 0.02f;
  c.motion.wheel_rw_sigma = 0.0f;
  c.sensor.sigma_range_m = 0.02f;
  c.sensor.sigma_bearing_rad = 0.008f;
  return c;
}

struct RunResult {
  double pose_rmse = 0.0;
  double final_err = 0.0;
  Estimate last{};
};

RunResult run(ParticleFilterCpu& f, const SyntheticWorld& w, int steps, uint64_t data_seed) {
  RunResult r;
  const auto data = w.generate(steps, data_seed);
  double se = 0.0;
  for (const auto& s : data) {
    REQUIRE(f.predict(s.wheels) == Status::kOk);
    REQUIRE(f.update(s.scan) == Status::kOk);
    const Estimate& e = f.estimate();
    const double d2 =
        (e.pose.x_m - s.x) * (e.pose.x_m - s.x) + (e.pose.y_m - s.y) * (e.pose.y_m - s.y);
    se += d2;
    r.final_err = std::sqrt(d2);
  }
  r.pose_rmse = std::sqrt(se / data.size());
  r.last = f.estimate();
  return r;
}

bool same_particles(const ParticleFilterCpu& a, const ParticleFilterCpu& b) {
  return std::memcmp(a.particles(), b.particles(), sizeof(Particle) * a.particle_count()) == 0;
}

}  // namespace

TEST_CASE("fastslam1 tracks the synthetic circle and maps its landmarks") {
  ParticleFilterCpu f;
  REQUIRE(f.init(base_config(Mode::kFastSlam1, 300, 1, 1)) == Status::kOk);
  SyntheticWorld w;
  const RunResult r = run(f, w, 600, 42);  // 60 s: more than one lap (50 s)
  MESSAGE("fastslam1 synthetic pose RMSE " << r.pose_rmse << " m");
  CHECK(r.pose_rmse < 0.05);
  CHECK(r.last.landmark_count == static_cast<int32_t>(w.landmarks.size()));
  // Every true landmark has an estimate within 5 cm.
  for (const auto& l : w.landmarks) {
    double best = 1e9;
    for (int k = 0; k < r.last.landmark_count; ++k) {
      best = std::min(best, std::hypot(r.last.map[k].x_m - l.first, r.last.map[k].y_m - l.second));
    }
    CHECK(best < 0.05);
  }
  // Covariance is a real covariance: symmetric, positive diagonal.
  CHECK(r.last.cov[0][0] > 0.0);
  CHECK(r.last.cov[2][2] > 0.0);
  CHECK(r.last.cov[0][1] == r.last.cov[1][0]);
  CHECK(f.stats().resamples > 0);
}

TEST_CASE("thesis mode tracks the synthetic circle within 10 cm") {
  ParticleFilterCpu f;
  FilterConfig c = base_config(Mode::kThesis, 300, 1, 1);
  c.motion.wheel_rel_sigma = 0.05f;
  REQUIRE(f.init(c) == Status::kOk);
  SyntheticWorld w;
  const RunResult r = run(f, w, 600, 42);
  MESSAGE("thesis synthetic pose RMSE " << r.pose_rmse << " m");
  CHECK(r.pose_rmse < 0.10);
  CHECK(r.last.landmark_count >= static_cast<int32_t>(w.landmarks.size()) - 1);
}

TEST_CASE("same seed and inputs give bit-identical particles; thread count does not matter") {
  SyntheticWorld w;
  for (Mode mode : {Mode::kFastSlam1, Mode::kThesis}) {
    ParticleFilterCpu a, b, c;
    FilterConfig cfg = base_config(mode, 2500, 1, 9);
    cfg.thesis.weight_sigma_bearing_rad = 0.01f;  // sharp weights: resampling happens
    cfg.thesis.weight_sigma_range_m = 0.05f;
    REQUIRE(a.init(cfg) == Status::kOk);
    cfg.threads = 2;
    REQUIRE(b.init(cfg) == Status::kOk);
    cfg.threads = 3;
    REQUIRE(c.init(cfg) == Status::kOk);
    (void)run(a, w, 80, 3);
    (void)run(b, w, 80, 3);
    (void)run(c, w, 80, 3);
    CHECK(same_particles(a, b));
    CHECK(same_particles(a, c));
    CHECK(std::memcmp(&a.estimate(), &c.estimate(), sizeof(Estimate)) == 0);
    INFO("mode " << static_cast<int>(mode));
    CHECK(a.stats().resamples > 0);
  }
}

TEST_CASE("the AVX2 update gives the baseline's bits" *
          doctest::skip(!cpu_isa_available(CpuIsa::kAvx2))) {
  SyntheticWorld w;
  for (Mode mode : {Mode::kFastSlam1, Mode::kThesis}) {
    INFO("mode " << static_cast<int>(mode));
    ParticleFilterCpu a(CpuIsa::kBaseline);
    ParticleFilterCpu b(CpuIsa::kAvx2);
    FilterConfig cfg = base_config(mode, 2000, 1, 11);
    cfg.thesis.weight_sigma_bearing_rad = 0.01f;
    cfg.thesis.weight_sigma_range_m = 0.05f;
    REQUIRE(a.init(cfg) == Status::kOk);
    REQUIRE(b.init(cfg) == Status::kOk);
    CHECK(a.cpu_isa() == CpuIsa::kBaseline);
    CHECK(b.cpu_isa() == CpuIsa::kAvx2);
    (void)run(a, w, 120, 5);
    (void)run(b, w, 120, 5);
    CHECK(same_particles(a, b));
    CHECK(std::memcmp(&a.estimate(), &b.estimate(), sizeof(Estimate)) == 0);
    CHECK(a.stats().resamples > 0);
  }
}

TEST_CASE("the backend's batched motion draws what particle_predict_* draws one at a time") {
  // The CPU backend draws the noise of many particles in one vectorised loop; the CUDA backend
  // calls particle_predict_* per thread. Both must give the same particles.
  for (CpuIsa isa : {CpuIsa::kBaseline, CpuIsa::kAuto}) {
    FilterConfig cfg = base_config(Mode::kFastSlam1, 700, 2, 21);  // 700: chunks and a remainder
    cfg.odometry.prior_rel = 0.02f;  // the calibration's noise widening in use (default 0)
    ParticleFilterCpu f(isa);
    REQUIRE(f.init(cfg) == Status::kOk);
    std::vector<Particle> ref(f.particles(), f.particles() + f.particle_count());
    // The backend corrects each input and widens its noise by the odometry calibration's
    // uncertainty (odometry_calibration.hpp) before the draws: the reference does the same.
    OdometryCalibrator cal;
    cal.configure(cfg.odometry);
    cal.reset();
    const WheelInput wheels{100000, 0.31f, 0.37f};
    REQUIRE(f.predict(wheels) == Status::kOk);  // the first step after init is step 1
    float left = 0.0f, right = 0.0f;
    cal.correct_wheels(wheels.left_rad, wheels.right_rad, cfg.geometry, &left, &right);
    const MotionNoise wheel_noise = cal.with_uncertainty(cfg.motion);
    CHECK(wheel_noise.wheel_rel_sigma > cfg.motion.wheel_rel_sigma);  // the prior is in use
    for (int32_t i = 0; i < f.particle_count(); ++i) {
      particle_predict_wheels(&ref[i], left, right, cfg.geometry, wheel_noise, cfg.mode,
                              RngKey{cfg.seed, 1, static_cast<uint32_t>(i), RngStream::kMotion});
    }
    CHECK(std::memcmp(ref.data(), f.particles(), sizeof(Particle) * ref.size()) == 0);
    const TwistInput twist{200000, 0.4f, -0.2f, 0.05f};
    REQUIRE(f.predict(twist) == Status::kOk);  // step 2
    float v = 0.0f, w = 0.0f;
    cal.correct_twist(twist.v_mps, twist.omega_radps, twist.dt_s, &v, &w);
    const MotionNoise twist_noise = cal.with_uncertainty(cfg.motion);
    for (int32_t i = 0; i < f.particle_count(); ++i) {
      particle_predict_twist(&ref[i], v, w, twist.dt_s, twist_noise, cfg.mode,
                             RngKey{cfg.seed, 2, static_cast<uint32_t>(i), RngStream::kMotion});
    }
    CHECK(std::memcmp(ref.data(), f.particles(), sizeof(Particle) * ref.size()) == 0);
  }
}

TEST_CASE("init resolves the instruction set and refuses one this host lacks") {
  FilterConfig cfg = base_config(Mode::kFastSlam1, 64, 1, 1);
  ParticleFilterCpu f;
  CHECK(f.cpu_isa() == CpuIsa::kAuto);
  REQUIRE(f.init(cfg) == Status::kOk);
  CHECK(f.cpu_isa() != CpuIsa::kAuto);
  CHECK(cpu_isa_available(f.cpu_isa()));
  CHECK(std::strcmp(to_string(f.cpu_isa()), "auto") != 0);
  ParticleFilterCpu g(CpuIsa::kAvx2);
  CHECK((g.init(cfg) == Status::kOk) == cpu_isa_available(CpuIsa::kAvx2));
}

TEST_CASE("a different seed gives a different cloud") {
  SyntheticWorld w;
  ParticleFilterCpu a, b;
  REQUIRE(a.init(base_config(Mode::kFastSlam1, 200, 1, 1)) == Status::kOk);
  REQUIRE(b.init(base_config(Mode::kFastSlam1, 200, 1, 2)) == Status::kOk);
  (void)run(a, w, 20, 3);
  (void)run(b, w, 20, 3);
  CHECK_FALSE(same_particles(a, b));
}

TEST_CASE("bad input is rejected, counted, and leaves the estimate untouched") {
  ParticleFilterCpu f;
  CHECK(f.predict(WheelInput{}) == Status::kNotInitialized);
  REQUIRE(f.init(base_config(Mode::kFastSlam1, 100, 1, 1)) == Status::kOk);
  SyntheticWorld w;
  (void)run(f, w, 30, 3);
  const Estimate before = f.estimate();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  CHECK(f.predict(WheelInput{0, nan, 1.0f}) == Status::kInvalidArgument);
  CHECK(f.predict(WheelInput{0, 1.0f, std::numeric_limits<float>::infinity()}) ==
        Status::kInvalidArgument);
  CHECK(f.predict(TwistInput{0, 0.5f, 0.1f, -0.1f}) == Status::kInvalidArgument);
  CHECK(f.predict(TwistInput{0, nan, 0.1f, 0.1f}) == Status::kInvalidArgument);
  Scan bad;
  bad.count = -1;
  CHECK(f.update(bad) == Status::kInvalidArgument);
  CHECK(f.stats().rejected_inputs == 5);
  CHECK(std::memcmp(&before, &f.estimate(), sizeof(Estimate)) == 0);
  // NaN observations inside a scan are skipped one by one, the rest is used.
  Scan mixed;
  mixed.count = 2;
  mixed.obs[0].range_m = nan;
  mixed.obs[1].range_m = 3.0f;
  mixed.obs[1].bearing_rad = nan;
  CHECK(f.update(mixed) == Status::kOk);
  CHECK(f.stats().rejected_observations == 2);
  CHECK(std::isfinite(f.estimate().pose.x_m));
}

TEST_CASE("config validation names the bad field") {
  FilterConfig c;
  const char* why = nullptr;
  CHECK(validate(c, &why) == Status::kOk);
  c.sensor.sigma_range_m = std::numeric_limits<float>::quiet_NaN();
  CHECK(validate(c, &why) == Status::kInvalidArgument);
  CHECK(std::strstr(why, "sigma_range_m") != nullptr);
  c = FilterConfig{};
  c.particles = -5;
  CHECK(validate(c, &why) == Status::kInvalidArgument);
  CHECK(std::strstr(why, "particles") != nullptr);
  ParticleFilterCpu f;
  CHECK(f.init(c) == Status::kInvalidArgument);
}

TEST_CASE("heading mean is circular across +-pi") {
  ParticleFilterCpu f;
  FilterConfig c = base_config(Mode::kFastSlam1, 4000, 1, 5);
  c.initial_pose = Pose2{0.0f, 0.0f, 3.13f};
  c.initial_sigma_theta_rad = 0.05f;  // about a third of the cloud is across +pi
  REQUIRE(f.init(c) == Status::kOk);
  const float err = wrap_angle(f.estimate().pose.theta_rad - 3.13f);
  CHECK(std::fabs(err) < 0.005f);
  // The arithmetic mean would be near 0 (the thesis's defect); the spread is the true one.
  CHECK(std::sqrt(f.estimate().cov[2][2]) == doctest::Approx(0.05).epsilon(0.05));
}

TEST_CASE("reset keeps working storage and restarts the map") {
  ParticleFilterCpu f;
  REQUIRE(f.init(base_config(Mode::kFastSlam1, 100, 2, 1)) == Status::kOk);
  SyntheticWorld w;
  (void)run(f, w, 50, 3);
  CHECK(f.estimate().landmark_count > 0);
  REQUIRE(f.reset(Pose2{1.0f, 2.0f, 0.5f}) == Status::kOk);
  CHECK(f.estimate().landmark_count == 0);
  CHECK(f.estimate().pose.x_m == doctest::Approx(1.0f));
  CHECK(f.estimate().pose.theta_rad == doctest::Approx(0.5f));
}
