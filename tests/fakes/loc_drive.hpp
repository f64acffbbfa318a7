// tests/fakes/loc_drive.hpp: a fixed map of poles and a robot driving a circle through it,
// observed by a mounted scanner with noise, misses and clutter: the localiser's test world
// (tests/estimator/test_localizer.cpp, tests/cuda/test_cuda_localizer.cpp).
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "estimator/config.hpp"
#include "estimator/site_map.hpp"
#include "estimator/types.hpp"
#include "fakes/synthetic_world.hpp"
#include "units/angle.hpp"

namespace poleslam::test {

using estimator::FilterConfig;
using estimator::kMaxObservations;
using estimator::Observation;
using estimator::Pose2;
using estimator::Scan;
using estimator::SiteLandmark;
using estimator::WheelInput;

/// `n` x `n` poles `spacing` apart from (0, 0), each nudged (seeded) so the map is not a perfect
/// lattice.
inline std::vector<SiteLandmark> grid_map(int n, double spacing, uint64_t seed, double jitter_m) {
  test::TestRng rng(seed);
  std::vector<SiteLandmark> out;
  for (int iy = 0; iy < n; ++iy) {
    for (int ix = 0; ix < n; ++ix) {
      SiteLandmark l;
      l.x_m = static_cast<float>(ix * spacing + jitter_m * (rng.uniform() - 0.5));
      l.y_m = static_cast<float>(iy * spacing + jitter_m * (rng.uniform() - 0.5));
      l.cov_xx = l.cov_yy = 1e-4f;
      l.id = static_cast<int32_t>(out.size());
      out.push_back(l);
    }
  }
  return out;
}

struct Drive {
  double cx = 13.5, cy = 13.5, radius = 6.0;  // a circle inside the map
  double speed = 0.5, dt = 0.1;
  double mount_x = 0.2, mount_y = 0.05, mount_yaw = 0.1;
  double sigma_r = 0.01, sigma_b = 0.003, max_range = 8.0;
  double miss_prob = 0.0;    ///< each visible pole is missed with this probability
  int clutter_per_scan = 0;  ///< stray reflectors anywhere in the field
};

struct Step {
  WheelInput wheels;
  Scan scan;
  double x, y, theta;
};

/// The robot drives the circle counter-clockwise from its bottom point; observations are in the
/// scanner frame (mounted as `d` says), with noise, misses and clutter.
inline std::vector<Step> drive(const Drive& d, const std::vector<SiteLandmark>& map, int steps,
                        uint64_t seed) {
  test::TestRng rng(seed);
  std::vector<Step> out;
  const double omega = d.speed / d.radius;
  const double wheel_r = 0.10, track = 0.53;
  for (int i = 1; i <= steps; ++i) {
    Step s{};
    const double ds = d.speed * d.dt;
    const double dth = omega * d.dt;
    s.wheels.stamp_us = static_cast<uint64_t>(i) * 100000u;
    s.wheels.left_rad = static_cast<float>((ds - 0.5 * track * dth) / wheel_r);
    s.wheels.right_rad = static_cast<float>((ds + 0.5 * track * dth) / wheel_r);
    const double t = i * d.dt * omega;
    s.x = d.cx + d.radius * std::sin(t);
    s.y = d.cy - d.radius * std::cos(t);
    s.theta = std::atan2(std::sin(t), std::cos(t));
    const double sx = s.x + std::cos(s.theta) * d.mount_x - std::sin(s.theta) * d.mount_y;
    const double sy = s.y + std::sin(s.theta) * d.mount_x + std::cos(s.theta) * d.mount_y;
    const double sth = s.theta + d.mount_yaw;
    s.scan.stamp_us = s.wheels.stamp_us;
    for (const SiteLandmark& l : map) {
      const double dx = l.x_m - sx;
      const double dy = l.y_m - sy;
      const double r = std::hypot(dx, dy);
      double b = std::atan2(dy, dx) - sth;
      b = std::atan2(std::sin(b), std::cos(b));
      if (r > d.max_range || r < 0.2 || std::fabs(b) > units::kHalfPi) continue;
      if (rng.uniform() < d.miss_prob) continue;
      if (s.scan.count >= kMaxObservations) break;
      Observation& o = s.scan.obs[s.scan.count++];
      o.range_m = static_cast<float>(r + d.sigma_r * rng.normal());
      o.bearing_rad = static_cast<float>(b + d.sigma_b * rng.normal());
    }
    for (int c = 0; c < d.clutter_per_scan && s.scan.count < kMaxObservations; ++c) {
      Observation& o = s.scan.obs[s.scan.count++];
      o.range_m = static_cast<float>(0.5 + 7.0 * rng.uniform());
      o.bearing_rad = static_cast<float>(units::kPi * (rng.uniform() - 0.5));
    }
    out.push_back(s);
  }
  return out;
}

inline FilterConfig config_for(const Drive& d, const Step& start, int particles) {
  FilterConfig c;
  c.particles = particles;
  c.sensor.mount_x_m = static_cast<float>(d.mount_x);
  c.sensor.mount_y_m = static_cast<float>(d.mount_y);
  c.sensor.mount_yaw_rad = static_cast<float>(d.mount_yaw);
  c.sensor.sigma_range_m = 0.015f;
  c.sensor.sigma_bearing_rad = 0.0045f;
  c.initial_pose = Pose2{static_cast<float>(start.x), static_cast<float>(start.y),
                         static_cast<float>(start.theta)};
  c.initial_sigma_xy_m = 0.02f;
  c.initial_sigma_theta_rad = 0.01f;
  return c;
}

/// The circle's bottom point, where drive() starts (heading 0).
inline Step start_of(const Drive& d) {
  Step s{};
  s.x = d.cx;
  s.y = d.cy - d.radius;
  return s;
}

}  // namespace poleslam::test
