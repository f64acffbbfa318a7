// A tiny deterministic world for estimator tests: a robot drives a circle among landmarks and
// sees them with Gaussian noise. Independent of the product's simulator on purpose, so the
// filter tests do not move when the simulator changes.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "estimator/types.hpp"
#include "units/angle.hpp"

namespace poleslam::test {

class TestRng {
 public:
  explicit TestRng(uint64_t seed) : s_(seed * 0x9E3779B97F4A7C15ull + 1) {}
  uint64_t next() {  // splitmix64
    uint64_t z = (s_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return (static_cast<double>(next() >> 11) + 0.5) / 9007199254740992.0; }
  double normal() {
    const double u1 = uniform();
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(units::kTwoPi * u2);
  }

 private:
  uint64_t s_;
};

struct SyntheticStep {
  estimator::WheelInput wheels;
  estimator::Scan scan;
  double x, y, theta;  // truth after the motion
};

struct SyntheticWorld {
  double radius_m = 4.0;
  double speed_mps = 0.5;
  double dt_s = 0.1;
  double wheel_radius_m = 0.10;
  double track_m = 0.53;
  double sigma_range_m = 0.01;
  double sigma_bearing_rad = 0.004;
  double max_range_m = 8.0;
  double wheel_noise_rel = 0.01;
  std::vector<std::pair<double, double>> landmarks{
      {-2.0, -1.0}, {5.5, 4.0}, {-5.5, 4.0}, {0.0, 8.5}, {3.0, -1.5}, {-3.0, 9.5}, {6.0, 9.0}};

  /// Circle centred at (0, 4) starting at (0, 0) heading +x, counter-clockwise.
  std::vector<SyntheticStep> generate(int steps, uint64_t seed) const {
    TestRng rng(seed);
    std::vector<SyntheticStep> out;
    const double omega = speed_mps / radius_m;
    double x = 0.0, y = 0.0, th = 0.0;
    for (int i = 1; i <= steps; ++i) {
      const double ds = speed_mps * dt_s;
      const double dth = omega * dt_s;
      // Exact wheel rotations for this arc, then encoder noise.
      const double right = (ds + 0.5 * track_m * dth) / wheel_radius_m;
      const double left = (ds - 0.5 * track_m * dth) / wheel_radius_m;
      SyntheticStep s{};
      s.wheels.stamp_us = static_cast<uint64_t>(i) * 100000u;
      s.wheels.left_rad = static_cast<float>(left * (1.0 + wheel_noise_rel * rng.normal()));
      s.wheels.right_rad = static_cast<float>(right * (1.0 + wheel_noise_rel * rng.normal()));
      const double t = i * dt_s * omega;
      x = radius_m * std::sin(t);
      y = radius_m * (1.0 - std::cos(t));
      th = std::atan2(std::sin(t), std::cos(t));
      s.x = x;
      s.y = y;
      s.theta = th;
      s.scan.stamp_us = s.wheels.stamp_us;
      for (size_t k = 0; k < landmarks.size(); ++k) {
        const double dx = landmarks[k].first - x;
        const double dy = landmarks[k].second - y;
        const double r = std::hypot(dx, dy);
        double b = std::atan2(dy, dx) - th;
        b = std::atan2(std::sin(b), std::cos(b));
        if (r > max_range_m || r < 0.2 || std::fabs(b) > units::kHalfPi) continue;
        if (s.scan.count >= estimator::kMaxObservations) break;
        estimator::Observation& o = s.scan.obs[s.scan.count++];
        o.range_m = static_cast<float>(r + sigma_range_m * rng.normal());
        o.bearing_rad = static_cast<float>(b + sigma_bearing_rad * rng.normal());
      }
      out.push_back(s);
    }
    return out;
  }
};

}  // namespace poleslam::test
