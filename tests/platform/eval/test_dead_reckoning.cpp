// The dead-reckoning baseline: exact integration of the inputs, no noise, no correction.
#include <doctest/doctest.h>

#include <cmath>

#include "eval/dead_reckoning.hpp"

using namespace poleslam;

namespace {
constexpr double kPi = 3.14159265358979323846;

void start(eval::DeadReckoning* dr, const estimator::Pose2& pose) {
  estimator::FilterConfig cfg;
  cfg.initial_pose = pose;
  REQUIRE(dr->init(cfg) == estimator::Status::kOk);
}
}  // namespace

TEST_CASE("a held twist integrates to the exact arc") {
  // GIVEN the robot at (1, 2) facing +y, WHEN it drives 0.5 m/s turning pi/8 rad/s for 4 s in
  // 0.1 s inputs (a quarter circle of radius 4/pi m, turning left)
  eval::DeadReckoning dr;
  start(&dr, {1.0f, 2.0f, static_cast<float>(kPi / 2)});
  for (int i = 1; i <= 40; ++i) {
    estimator::TwistInput in{static_cast<uint64_t>(i) * 100000, 0.5f, static_cast<float>(kPi / 8),
                             0.1f};
    REQUIRE(dr.predict(in) == estimator::Status::kOk);
  }
  // THEN it ends a radius to the left and ahead of the start, facing -x
  const double r = 4.0 / kPi;
  const estimator::Pose2 p = dr.estimate().pose;
  CHECK(p.x_m == doctest::Approx(1.0 - r).epsilon(1e-5));
  CHECK(p.y_m == doctest::Approx(2.0 + r).epsilon(1e-5));
  CHECK(std::fabs(std::remainder(p.theta_rad - kPi, 2 * kPi)) < 1e-5);  // +-pi: one heading
  CHECK(dr.stats().predictions == 40);
  CHECK(dr.estimate().landmark_count == 0);
}

TEST_CASE("wheel increments use the configured geometry") {
  eval::DeadReckoning dr;
  start(&dr, {0.0f, 0.0f, 0.0f});
  // 1 rad on both wheels of radius 0.10 m: 0.1 m straight ahead.
  REQUIRE(dr.predict(estimator::WheelInput{1000, 1.0f, 1.0f}) == estimator::Status::kOk);
  CHECK(dr.estimate().pose.x_m == doctest::Approx(0.1));
  CHECK(dr.estimate().pose.y_m == doctest::Approx(0.0));
}

TEST_CASE("updates do not move it; bad inputs are refused and counted") {
  eval::DeadReckoning dr;
  start(&dr, {0.0f, 0.0f, 0.0f});
  estimator::Scan scan;
  scan.stamp_us = 5;
  scan.count = 1;
  scan.obs[0] = estimator::Observation{2.0f, 0.1f, -1};
  REQUIRE(dr.update(scan) == estimator::Status::kOk);
  CHECK(dr.estimate().pose.x_m == 0.0f);
  CHECK(dr.stats().updates == 1);
  CHECK(dr.predict(estimator::TwistInput{1, NAN, 0.0f, 0.1f}) ==
        estimator::Status::kInvalidArgument);
  CHECK(dr.predict(estimator::TwistInput{1, 1.0f, 0.0f, 0.0f}) ==
        estimator::Status::kInvalidArgument);
  CHECK(dr.predict(estimator::TwistInput{1, 1.0f, 0.0f, 11.0f}) ==
        estimator::Status::kInvalidArgument);
  CHECK(dr.predict(estimator::WheelInput{1, INFINITY, 0.0f}) ==
        estimator::Status::kInvalidArgument);
  CHECK(dr.stats().rejected_inputs == 4);
  CHECK(dr.estimate().pose.x_m == 0.0f);
  eval::DeadReckoning fresh;
  CHECK(fresh.predict(estimator::TwistInput{1, 1.0f, 0.0f, 0.1f}) ==
        estimator::Status::kNotInitialized);
}
