#include "eval/dead_reckoning.hpp"

#include <cmath>

#include "estimator/motion_model.hpp"

namespace poleslam::eval {

namespace {
// The filter refuses longer twist holds (estimator/src/particle_filter_cpu.cpp); the baseline
// must see the same inputs to be comparable.
constexpr float kMaxTwistDtS = 10.0f;
}  // namespace

estimator::Status DeadReckoning::init(const estimator::FilterConfig& config) {
  const char* why = nullptr;
  if (estimator::validate(config, &why) != estimator::Status::kOk) {
    return estimator::Status::kInvalidArgument;
  }
  config_ = config;
  initialized_ = true;
  stats_ = estimator::FilterStats{};
  return reset(config.initial_pose);
}

estimator::Status DeadReckoning::reset(const estimator::Pose2& pose) {
  if (!initialized_) return estimator::Status::kNotInitialized;
  estimate_ = estimator::Estimate{};
  estimate_.pose = pose;
  estimate_.neff = 1.0;
  return estimator::Status::kOk;
}

estimator::Status DeadReckoning::predict(const estimator::WheelInput& in) {
  if (!initialized_) return estimator::Status::kNotInitialized;
  if (!std::isfinite(in.left_rad) || !std::isfinite(in.right_rad)) {
    stats_.rejected_inputs++;
    return estimator::Status::kInvalidArgument;
  }
  float ds = 0.0f;
  float dth = 0.0f;
  estimator::wheels_to_motion(in.left_rad, in.right_rad, config_.geometry, &ds, &dth);
  estimate_.pose = estimator::motion_arc(estimate_.pose, ds, dth);
  estimate_.stamp_us = in.stamp_us;
  stats_.predictions++;
  return estimator::Status::kOk;
}

estimator::Status DeadReckoning::predict(const estimator::TwistInput& in) {
  if (!initialized_) return estimator::Status::kNotInitialized;
  if (!std::isfinite(in.v_mps) || !std::isfinite(in.omega_radps) || !std::isfinite(in.dt_s) ||
      in.dt_s <= 0.0f || in.dt_s > kMaxTwistDtS) {
    stats_.rejected_inputs++;
    return estimator::Status::kInvalidArgument;
  }
  estimate_.pose =
      estimator::motion_arc(estimate_.pose, in.v_mps * in.dt_s, in.omega_radps * in.dt_s);
  estimate_.stamp_us = in.stamp_us;
  stats_.predictions++;
  return estimator::Status::kOk;
}

estimator::Status DeadReckoning::update(const estimator::Scan& scan) {
  if (!initialized_) return estimator::Status::kNotInitialized;
  estimate_.stamp_us = scan.stamp_us;
  stats_.updates++;
  return estimator::Status::kOk;
}

}  // namespace poleslam::eval
