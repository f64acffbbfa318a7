// FastSLAM 2.0: the motion prior's covariance against Monte Carlo, the proposal and its weight
// against a brute-force posterior on a grid, and the filter end to end.
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "estimator/motion_cov.hpp"
#include "estimator/particle_filter_cpu.hpp"
#include "estimator/particle_steps.hpp"
#include "estimator/step_setup.hpp"
#include "fakes/synthetic_world.hpp"
#include "units/angle.hpp"

using namespace poleslam::estimator;

namespace {

/// Pose error of `p` against `ref`, in ref's robot frame.
void frame_error(const double* ref, const double* p, double* e) {
  const double dx = p[0] - ref[0];
  const double dy = p[1] - ref[1];
  const double c = std::cos(ref[2]);
  const double s = std::sin(ref[2]);
  e[0] = c * dx + s * dy;
  e[1] = -s * dx + c * dy;
  e[2] = std::remainder(p[2] - ref[2], 2.0 * poleslam::units::kPi);
}

void integrate_arc(double* pose, double ds, double dth) {
  const double h = 0.5 * dth;
  const double chord = std::fabs(h) < 1e-9 ? ds : ds * std::sin(h) / h;
  pose[0] += chord * std::cos(pose[2] + h);
  pose[1] += chord * std::sin(pose[2] + h);
  pose[2] += dth;
}

}  // namespace

TEST_CASE("MotionCovariance matches the Monte Carlo spread of noisy wheel inputs") {
  // GIVEN 50 wheel inputs along a curve, each wheel with the filter's noise model
  RobotGeometry g;
  MotionNoise n;
  n.wheel_rw_sigma = 0.01f;
  n.wheel_rel_sigma = 0.02f;
  n.wheel_abs_sigma_rad = 0.001f;
  std::vector<std::pair<float, float>> inputs;
  for (int i = 0; i < 50; ++i) inputs.push_back({0.08f + 0.001f * i, 0.11f - 0.0005f * i});
  MotionCovariance mc;
  for (const auto& in : inputs) mc.add_wheels(in.first, in.second, g, n);
  float q[6];
  mc.packed(q);
  // WHEN the same inputs are drawn 40,000 times and integrated exactly
  double nominal[3] = {0.0, 0.0, 0.3};
  for (const auto& in : inputs) {
    integrate_arc(nominal, g.wheel_radius_m * (in.first + in.second) * 0.5,
                  g.wheel_radius_m * (in.second - in.first) / g.track_width_m);
  }
  std::mt19937_64 rng(7);
  std::normal_distribution<double> nd(0.0, 1.0);
  const int kRuns = 40000;
  double sum[3][3] = {};
  for (int r = 0; r < kRuns; ++r) {
    double p[3] = {0.0, 0.0, 0.3};
    for (const auto& in : inputs) {
      const double l = in.first + nd(rng) * wheel_sigma(in.first, n);
      const double rr = in.second + nd(rng) * wheel_sigma(in.second, n);
      integrate_arc(p, g.wheel_radius_m * (l + rr) * 0.5,
                    g.wheel_radius_m * (rr - l) / g.track_width_m);
    }
    double e[3];
    frame_error(nominal, p, e);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) sum[i][j] += e[i] * e[j];
  }
  // THEN the accumulated covariance (robot frame at the end) is the sample covariance
  const double mcq[6] = {sum[0][0] / kRuns, sum[0][1] / kRuns, sum[0][2] / kRuns,
                         sum[1][1] / kRuns, sum[1][2] / kRuns, sum[2][2] / kRuns};
  const double scale[6] = {mcq[0], std::sqrt(mcq[0] * mcq[3]), std::sqrt(mcq[0] * mcq[5]),
                           mcq[3], std::sqrt(mcq[3] * mcq[5]), mcq[5]};
  for (int i = 0; i < 6; ++i) {
    CAPTURE(i);
    CHECK(std::fabs(q[i] - mcq[i]) < 0.05 * scale[i]);
  }
  CHECK(mc.travel_m() == doctest::Approx(0.5056).epsilon(1e-3));
}

TEST_CASE("the FastSLAM 2.0 proposal and weight match a brute-force posterior") {
  // GIVEN a particle whose motion prior N(mu0, Q) is wide compared with two precise
  // observations of two known landmarks (the case FastSLAM 2.0 is for)
  FilterConfig cfg;
  cfg.sensor.sigma_range_m = 0.02f;
  cfg.sensor.sigma_bearing_rad = 0.01f;
  // (the range sd constant, or mostly proportional to the range: 0.005 m + 0.5 % of 3.6-3.7 m,
  // which the brute force below evaluates at each observation's range)
  SUBCASE("constant range sd") {
    cfg.sensor.sigma_range_rel = 0.0f;
  }
  SUBCASE("range sd growing with the range") {
    cfg.sensor.sigma_range_m = 0.005f;
    cfg.sensor.sigma_range_rel = 0.005f;
  }
  const UpdateParams u = make_update_params(cfg);
  const float sr = u.sigma_range_m;
  const float sr_rel = u.sigma_range_rel;
  const float sb2 = u.sigma_bearing_rad * u.sigma_bearing_rad;
  const double mu0[3] = {1.0, 2.0, 0.4};
  const float qw[6] = {0.03f * 0.03f, 0.0002f, 0.0001f, 0.04f * 0.04f, -0.0001f, 0.02f * 0.02f};
  const double lm[2][2] = {{4.0, 3.5}, {2.5, 5.0}};
  const float lm_var = 0.01f * 0.01f;
  // The truth is off the prior mean; the observations are exact from it.
  const double truth[3] = {1.03, 1.96, 0.41};
  double z[2][2];
  for (int j = 0; j < 2; ++j) {
    const double dx = lm[j][0] - truth[0];
    const double dy = lm[j][1] - truth[1];
    z[j][0] = std::hypot(dx, dy);
    z[j][1] = std::remainder(std::atan2(dy, dx) - truth[2], 2.0 * poleslam::units::kPi);
  }
  // WHEN the proposal is built from the pairs evaluated at the prior mean
  const float c = static_cast<float>(std::cos(mu0[2]));
  const float s = static_cast<float>(std::sin(mu0[2]));
  PoseInfo info;
  pose_info_clear(&info);
  double log_det_s = 0.0;
  for (int j = 0; j < 2; ++j) {
    const float wx = static_cast<float>(lm[j][0] - mu0[0]);
    const float wy = static_cast<float>(lm[j][1] - mu0[1]);
    const PairEval e =
        pair_evaluate<true>(c * wx + s * wy, -s * wx + c * wy, wx, wy, Sym2{lm_var, 0.0f, lm_var},
                            static_cast<float>(z[j][0]), static_cast<float>(std::cos(z[j][1])),
                            static_cast<float>(std::sin(z[j][1])), sr, sr_rel, sb2);
    REQUIRE(e.state == 1);
    log_det_s += std::log(static_cast<double>(det(e.s)));
    pose_info_add(&info, e.nr, e.nb, e.s, e.h, 0.0f, 0.0f);
  }
  const Proposal prop = fs2_proposal(qw, info);
  const double fs2_log_lik = -0.5 * (info.q - prop.b_sigma_b) - 2.0 * 1.8378770664093453 -
                             0.5 * log_det_s - 0.5 * prop.log_det_m;
  // AND the exact posterior prior x likelihood (landmark uncertainty in S) is summed on a grid
  const double qm[3][3] = {{qw[0], qw[1], qw[2]}, {qw[1], qw[3], qw[4]}, {qw[2], qw[4], qw[5]}};
  // Inverse and determinant of Q (double).
  const double d = qm[0][0] * (qm[1][1] * qm[2][2] - qm[1][2] * qm[2][1]) -
                   qm[0][1] * (qm[1][0] * qm[2][2] - qm[1][2] * qm[2][0]) +
                   qm[0][2] * (qm[1][0] * qm[2][1] - qm[1][1] * qm[2][0]);
  double qi[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const int i1 = (j + 1) % 3, i2 = (j + 2) % 3, j1 = (i + 1) % 3, j2 = (i + 2) % 3;
      qi[i][j] = (qm[i1][j1] * qm[i2][j2] - qm[i1][j2] * qm[i2][j1]) / d;
    }
  const int kN = 61;
  const double half[3] = {5 * 0.03, 5 * 0.04, 5 * 0.02};
  double w_sum = 0.0, m[3] = {}, mm[3][3] = {};
  const double cell =
      (2 * half[0] / (kN - 1)) * (2 * half[1] / (kN - 1)) * (2 * half[2] / (kN - 1));
  for (int a = 0; a < kN; ++a)
    for (int b = 0; b < kN; ++b)
      for (int t = 0; t < kN; ++t) {
        const double e[3] = {-half[0] + 2 * half[0] * a / (kN - 1),
                             -half[1] + 2 * half[1] * b / (kN - 1),
                             -half[2] + 2 * half[2] * t / (kN - 1)};
        double prior_q = 0.0;
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j) prior_q += e[i] * qi[i][j] * e[j];
        double ll = -0.5 * prior_q - 1.5 * std::log(2 * poleslam::units::kPi) - 0.5 * std::log(d);
        const double x = mu0[0] + e[0], y = mu0[1] + e[1], th = mu0[2] + e[2];
        for (int j = 0; j < 2; ++j) {
          const double dx = lm[j][0] - x, dy = lm[j][1] - y;
          const double r2 = dx * dx + dy * dy, r = std::sqrt(r2);
          // S = H P H^T + R with P = lm_var I: H H^T = diag(1, 1 / r^2)
          const double sr_j = double(sr) + double(sr_rel) * z[j][0];  // at the observed range
          const double s_rr = lm_var + sr_j * sr_j, s_bb = lm_var / r2 + sb2;
          const double nr = z[j][0] - r;
          const double nb =
              std::remainder(z[j][1] - (std::atan2(dy, dx) - th), 2.0 * poleslam::units::kPi);
          ll += -0.5 * (nr * nr / s_rr + nb * nb / s_bb) - std::log(2 * poleslam::units::kPi) -
                0.5 * std::log(s_rr * s_bb);
        }
        const double w = std::exp(ll) * cell;
        w_sum += w;
        for (int i = 0; i < 3; ++i) {
          m[i] += w * e[i];
          for (int j = 0; j < 3; ++j) mm[i][j] += w * e[i] * e[j];
        }
      }
  for (int i = 0; i < 3; ++i) m[i] /= w_sum;
  double cov[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) cov[i][j] = mm[i][j] / w_sum - m[i] * m[j];
  // THEN the proposal's mean and covariance are the posterior's (first-order: a few per cent of
  // the posterior sd), and the weight is the marginal likelihood
  const double sd[3] = {std::sqrt(cov[0][0]), std::sqrt(cov[1][1]), std::sqrt(cov[2][2])};
  for (int i = 0; i < 3; ++i) {
    CAPTURE(i);
    CHECK(std::fabs(prop.mean[i] - m[i]) < 0.1 * sd[i]);
    // The observations pull the mean towards the truth, far beyond the posterior's spread.
    CHECK(std::fabs(m[i] - (truth[i] - mu0[i])) < 3.0 * sd[i]);
  }
  const int idx[3][3] = {{0, 1, 2}, {1, 3, 4}, {2, 4, 5}};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      CAPTURE(i);
      CAPTURE(j);
      CHECK(std::fabs(prop.cov[idx[i][j]] - cov[i][j]) < 0.1 * sd[i] * sd[j]);
    }
  // Narrower than the prior in every direction: the observations take part.
  MESSAGE("posterior sd " << sd[0] << " " << sd[1] << " " << sd[2]);
  CHECK(cov[0][0] < 0.6 * qw[0]);
  CHECK(cov[1][1] < 0.6 * qw[3]);
  CHECK(cov[2][2] < 0.6 * qw[5]);
  CHECK(fs2_log_lik == doctest::Approx(std::log(w_sum)).epsilon(0.02));
}

TEST_CASE("fastslam2 tracks the synthetic circle, deterministically, for any thread count") {
  auto run = [](int threads, float wheel_rel) {
    FilterConfig c;
    c.mode = Mode::kFastSlam2;
    c.particles = 200;
    c.threads = threads;
    c.seed = 3;
    c.motion.wheel_rel_sigma = wheel_rel;
    c.motion.wheel_rw_sigma = 0.0f;
    c.sensor.sigma_range_m = 0.02f;
    c.sensor.sigma_bearing_rad = 0.008f;
    auto f = std::make_unique<ParticleFilterCpu>();
    REQUIRE(f->init(c) == Status::kOk);
    poleslam::test::SyntheticWorld w;
    const auto data = w.generate(600, 42);
    double se = 0.0;
    for (const auto& s : data) {
      REQUIRE(f->predict(s.wheels) == Status::kOk);
      REQUIRE(f->update(s.scan) == Status::kOk);
      const Estimate& e = f->estimate();
      se += (e.pose.x_m - s.x) * (e.pose.x_m - s.x) + (e.pose.y_m - s.y) * (e.pose.y_m - s.y);
    }
    return std::make_pair(std::sqrt(se / data.size()), std::move(f));
  };
  // The motion noise set 10x too high: FastSLAM 2.0's proposal narrows it with the observations.
  auto one = run(1, 0.1f);
  auto two = run(3, 0.1f);
  MESSAGE("fastslam2 synthetic pose RMSE " << one.first << " m (wheel_rel_sigma 0.1)");
  CHECK(one.first < 0.03);
  CHECK(one.first == two.first);
  CHECK(std::memcmp(one.second->particles(), two.second->particles(),
                    sizeof(Particle) * one.second->particle_count()) == 0);
  CHECK(one.second->stats().resamples > 0);
}
