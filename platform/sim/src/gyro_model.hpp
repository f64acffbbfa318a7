// The simulators' yaw-rate sensor (GyroConfig): one reading per control tick, drawn from the
// counter-based generator, so a world with a gyro gives the same slip, scans and noise draws as
// the same world without one.
#pragma once

#include <cmath>
#include <cstdint>

#include "random.hpp"
#include "sim/simulator.hpp"

namespace poleslam::sim::detail {

class GyroModel {
 public:
  GyroModel(const GyroConfig& config, uint32_t stream)
      : config_(config), stream_(stream), bias_radps_(config.bias_radps) {}

  /// The reading of tick `tick`, during which the robot truly turned by `turn_rad` in `dt_s`.
  /// The bias walks first (index 1), then white noise is added (index 0). Call once per tick,
  /// in order: the bias is a running sum.
  double read(const CounterRng& rng, uint64_t tick, double turn_rad, double dt_s) {
    if (config_.bias_walk_radps_per_sqrt_s > 0.0) {
      bias_radps_ +=
          config_.bias_walk_radps_per_sqrt_s * std::sqrt(dt_s) * rng.normal(stream_, tick, 1);
    }
    const double noise = config_.rate_sigma_radps > 0.0
                             ? config_.rate_sigma_radps * rng.normal(stream_, tick, 0)
                             : 0.0;
    return (1.0 + config_.scale_error_rel) * turn_rad / dt_s + bias_radps_ + noise;
  }

  double bias_radps() const { return bias_radps_; }

 private:
  GyroConfig config_;
  uint32_t stream_;
  double bias_radps_;
};

}  // namespace poleslam::sim::detail
