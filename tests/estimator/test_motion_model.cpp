// Motion model against closed-form arcs and the thesis formula.
#include <doctest/doctest.h>

#include <cmath>

#include "estimator/motion_model.hpp"
#include "estimator/particle_steps.hpp"
#include "units/angle.hpp"

using namespace poleslam::estimator;

TEST_CASE("motion_arc follows a circle exactly") {
  // GIVEN a robot at the origin heading +x on a circle of radius R centred at (0, R)
  const double radius = 2.5;
  for (double phi : {0.01, 0.3, 1.0, 2.0, -0.7}) {
    const float ds = static_cast<float>(radius * std::fabs(phi));
    const float dth = static_cast<float>(phi);
    const double sign = phi > 0 ? 1.0 : -1.0;
    // WHEN it travels an arc turning by phi
    const Pose2 p = motion_arc(Pose2{0.0f, 0.0f, 0.0f}, ds, dth);
    // THEN it lands on the circle at angle phi: x = R sin|phi|, y = sign R (1 - cos phi)
    CHECK(p.x_m == doctest::Approx(radius * std::sin(std::fabs(phi))).epsilon(1e-5));
    CHECK(p.y_m == doctest::Approx(sign * radius * (1.0 - std::cos(phi))).epsilon(1e-5));
    CHECK(p.theta_rad == doctest::Approx(phi).epsilon(1e-6));
  }
}

TEST_CASE("motion_arc composes: many small arcs equal one big arc") {
  Pose2 p{1.0f, -2.0f, 0.4f};
  for (int i = 0; i < 100; ++i) p = motion_arc(p, 0.03f, 0.01f);
  const Pose2 q = motion_arc(Pose2{1.0f, -2.0f, 0.4f}, 3.0f, 1.0f);
  CHECK(p.x_m == doctest::Approx(q.x_m).epsilon(1e-4));
  CHECK(p.y_m == doctest::Approx(q.y_m).epsilon(1e-4));
  CHECK(p.theta_rad == doctest::Approx(q.theta_rad).epsilon(1e-5));
}

TEST_CASE("straight line and turning on the spot") {
  const Pose2 a = motion_arc(Pose2{0.0f, 0.0f, 0.5f}, 2.0f, 0.0f);
  CHECK(a.x_m == doctest::Approx(2.0 * std::cos(0.5)));
  CHECK(a.y_m == doctest::Approx(2.0 * std::sin(0.5)));
  const Pose2 b = motion_arc(Pose2{1.0f, 1.0f, 3.0f}, 0.0f, 0.5f);
  CHECK(b.x_m == doctest::Approx(1.0));
  CHECK(b.y_m == doctest::Approx(1.0));
  CHECK(b.theta_rad == doctest::Approx(3.5 - 2 * poleslam::units::kPi).epsilon(1e-6));  // wrapped
}

TEST_CASE("wheel rotations to distance and heading (thesis 3.2)") {
  RobotGeometry g;
  g.wheel_radius_m = 0.1f;
  g.track_width_m = 0.5f;
  float ds, dth;
  wheels_to_motion(2.0f, 4.0f, g, &ds, &dth);
  CHECK(ds == doctest::Approx(0.1 * (4.0 + 2.0) / 2.0));
  CHECK(dth == doctest::Approx(0.1 * (4.0 - 2.0) / 0.5));
}

TEST_CASE("thesis midpoint update is the thesis formula, and differs from the arc by S(1-sinc)") {
  const float ds = 1.0f;
  const float dth = 0.8f;
  const Pose2 t = motion_thesis(Pose2{0.0f, 0.0f, 0.0f}, ds, dth);
  CHECK(t.x_m == doctest::Approx(std::cos(0.4)));
  CHECK(t.y_m == doctest::Approx(std::sin(0.4)));
  const Pose2 a = motion_arc(Pose2{0.0f, 0.0f, 0.0f}, ds, dth);
  const double chord = std::sin(0.4) / 0.4;
  CHECK(a.x_m == doctest::Approx(chord * std::cos(0.4)));
  CHECK(std::hypot(t.x_m - a.x_m, t.y_m - a.y_m) == doctest::Approx(1.0 - chord).epsilon(1e-4));
}

TEST_CASE("wheel noise spreads particles as configured") {
  // GIVEN 20000 particles driving 1 rad on each wheel with 5 % relative wheel noise
  RobotGeometry g;
  MotionNoise n;
  n.wheel_rel_sigma = 0.05f;
  const int m = 20000;
  double sum = 0.0, sum2 = 0.0;
  for (int i = 0; i < m; ++i) {
    Particle p{};
    particle_reset(&p, Pose2{});
    particle_predict_wheels(&p, 1.0f, 1.0f, g, n, Mode::kFastSlam1,
                            RngKey{7, 1, static_cast<uint32_t>(i), RngStream::kMotion});
    sum += p.pose.x_m;
    sum2 += p.pose.x_m * p.pose.x_m;
  }
  const double mean = sum / m;
  const double sd = std::sqrt(sum2 / m - mean * mean);
  // THEN distance = R (l + r)/2: mean 0.1 m, sd = 0.1 * 0.05 / sqrt(2) (two independent wheels)
  CHECK(mean == doctest::Approx(0.1).epsilon(2e-3));
  CHECK(sd == doctest::Approx(0.1 * 0.05 / std::sqrt(2.0)).epsilon(0.05));
}

TEST_CASE("zero noise gives the deterministic motion exactly") {
  RobotGeometry g;
  MotionNoise n;
  n.wheel_rel_sigma = 0.0f;
  n.wheel_abs_sigma_rad = 0.0f;
  n.wheel_rw_sigma = 0.0f;
  Particle p{};
  particle_reset(&p, Pose2{1.0f, 2.0f, 0.3f});
  particle_predict_wheels(&p, 1.0f, 1.5f, g, n, Mode::kFastSlam1,
                          RngKey{1, 1, 0, RngStream::kMotion});
  float ds, dth;
  wheels_to_motion(1.0f, 1.5f, g, &ds, &dth);
  const Pose2 e = motion_arc(Pose2{1.0f, 2.0f, 0.3f}, ds, dth);
  CHECK(p.pose.x_m == e.x_m);
  CHECK(p.pose.y_m == e.y_m);
  CHECK(p.pose.theta_rad == e.theta_rad);
}

TEST_CASE("wrap_angle maps into (-pi, pi] without loops") {
  CHECK(wrap_angle(3.0f * kPi) == doctest::Approx(kPi));
  CHECK(wrap_angle(-kPi) == doctest::Approx(kPi));
  CHECK(wrap_angle(1e7f) <= kPi);
  CHECK(wrap_angle(1e7f) > -kPi);
  CHECK(wrap_angle(0.5f) == 0.5f);
}
