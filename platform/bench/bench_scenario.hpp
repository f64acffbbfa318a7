// platform/bench/bench_scenario.hpp: the synthetic world every filter benchmark uses, so CPU and
// CUDA figures are comparable: 20 landmarks on a ring of radius 5 m, the robot driving a circle
// of radius 2 m inside it at 0.5 m/s with 10 Hz scans, each scan carrying the 8 nearest landmarks
// inside a 180-degree field (so maps fill to 20 landmarks and every update sees 8 observations).
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "estimator/capacity.hpp"
#include "estimator/types.hpp"
#include "units/angle.hpp"

namespace poleslam::bench {

struct ScenarioStep {
  estimator::WheelInput wheels;
  estimator::Scan scan;
};

struct Scenario {
  std::vector<ScenarioStep> steps;
  int32_t warmup_steps = 0;  ///< one full lap: afterwards every particle holds the whole ring
  estimator::Pose2 start;
};

/// Deterministic scenario with `timed_steps` steps after a warm-up lap.
inline Scenario make_ring_scenario(int32_t timed_steps, int32_t observations = 8,
                                   int32_t landmarks = 20, uint64_t seed = 1) {
  Scenario sc;
  using units::kPi;
  const double ring_r = 5.0, path_r = 2.0, speed = 0.5, dt = 0.1;
  const double wheel_r = 0.10, track = 0.53;
  const double omega = speed / path_r;
  const int32_t lap = static_cast<int32_t>(std::ceil(2.0 * kPi / (omega * dt)));
  sc.warmup_steps = lap;
  sc.start = estimator::Pose2{0.0f, static_cast<float>(-path_r), 0.0f};
  uint64_t s = seed * 0x9E3779B97F4A7C15ull + 7;
  auto uniform = [&s]() {
    uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return (static_cast<double>(z >> 11) + 0.5) / 9007199254740992.0;
  };
  auto normal = [&]() {
    return std::sqrt(-2.0 * std::log(uniform())) * std::cos(2.0 * kPi * uniform());
  };
  const int32_t total = lap + timed_steps;
  sc.steps.resize(static_cast<size_t>(total));
  for (int32_t i = 0; i < total; ++i) {
    ScenarioStep& st = sc.steps[static_cast<size_t>(i)];
    const double ds = speed * dt, dth = omega * dt;
    st.wheels.stamp_us = static_cast<uint64_t>(i + 1) * 100000u;
    st.wheels.left_rad =
        static_cast<float>((ds - 0.5 * track * dth) / wheel_r * (1.0 + 0.01 * normal()));
    st.wheels.right_rad =
        static_cast<float>((ds + 0.5 * track * dth) / wheel_r * (1.0 + 0.01 * normal()));
    const double a = -0.5 * kPi + (i + 1) * omega * dt;  // angle on the path circle
    const double x = path_r * std::cos(a), y = path_r * std::sin(a), th = a + 0.5 * kPi;
    // The nearest `observations` landmarks inside the forward half plane.
    double best_r[estimator::kMaxObservations];
    double best_b[estimator::kMaxObservations];
    int32_t n = 0;
    const int32_t want =
        observations < estimator::kMaxObservations ? observations : estimator::kMaxObservations;
    for (int32_t k = 0; k < landmarks; ++k) {
      const double la = 2.0 * kPi * k / landmarks;
      const double dx = ring_r * std::cos(la) - x, dy = ring_r * std::sin(la) - y;
      const double r = std::hypot(dx, dy);
      const double b = std::remainder(std::atan2(dy, dx) - th, 2.0 * kPi);
      if (std::fabs(b) > 0.5 * kPi || r > 8.0) continue;
      int32_t at = n < want ? n++ : want;
      while (at > 0 && best_r[at - 1] > r) {
        if (at < want) {
          best_r[at] = best_r[at - 1];
          best_b[at] = best_b[at - 1];
        }
        --at;
      }
      if (at < want) {
        best_r[at] = r;
        best_b[at] = b;
      }
    }
    st.scan.stamp_us = st.wheels.stamp_us;
    st.scan.count = n;
    for (int32_t j = 0; j < n; ++j) {
      st.scan.obs[j].range_m = static_cast<float>(best_r[j] + 0.01 * normal());
      st.scan.obs[j].bearing_rad = static_cast<float>(best_b[j] + 0.004 * normal());
      st.scan.obs[j].known_id = -1;
    }
  }
  return sc;
}

}  // namespace poleslam::bench
