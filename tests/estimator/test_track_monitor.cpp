// The track monitor (estimator/track_monitor.hpp): observations judged against the reported
// estimate; degraded while the explained fraction stays low.
#include <doctest/doctest.h>

#include <cmath>

#include "estimator/config.hpp"
#include "estimator/track_monitor.hpp"

namespace est = poleslam::estimator;

namespace {

// The robot at the origin, heading 0, a small pose covariance; one confirmed landmark 5 m ahead.
est::Estimate estimate_with_pole() {
  est::Estimate e;
  e.pose = est::Pose2{0.0f, 0.0f, 0.0f};
  e.cov[0][0] = e.cov[1][1] = 1e-4;
  e.cov[2][2] = 1e-6;
  e.landmark_count = 1;
  e.map[0].x_m = 5.0f;
  e.map[0].y_m = 0.0f;
  e.map[0].cov_xx = e.map[0].cov_yy = 1e-4f;
  e.map[0].seen_count = 10;
  return e;
}

est::Scan one_observation(uint64_t stamp_us, float range_m, float bearing_rad) {
  est::Scan s;
  s.stamp_us = stamp_us;
  s.count = 1;
  s.obs[0].range_m = range_m;
  s.obs[0].bearing_rad = bearing_rad;
  return s;
}

est::FilterConfig config() {
  est::FilterConfig c;
  c.sensor.sigma_range_m = 0.02f;
  c.sensor.sigma_bearing_rad = 0.005f;
  c.track.window_observations = 10.0f;
  c.track.degraded_below = 0.5f;
  return c;
}

}  // namespace

TEST_CASE("track monitor: observations where the map says are explained") {
  est::TrackMonitor m(config());
  CHECK_FALSE(m.quality().judged);
  CHECK(std::isnan(m.quality().explained_ratio));  // nothing judged is not a ratio
  const est::Estimate e = estimate_with_pole();
  for (uint64_t k = 0; k < 50; ++k) m.observe(one_observation(k * 100000, 5.01f, 0.002f), e);
  const est::TrackQuality& q = m.quality();
  CHECK(q.judged);
  CHECK(q.explained_ratio == doctest::Approx(1.0));
  CHECK(q.observations_explained == 50);
  CHECK(q.observations_unexplained == 0);
  CHECK(q.scans_counted == 50);
  CHECK_FALSE(q.degraded);
  CHECK(q.episodes == 0);
}

TEST_CASE("track monitor: a pose that no longer explains the scans degrades, then recovers") {
  est::TrackMonitor m(config());
  const est::Estimate e = estimate_with_pole();
  // 20 good scans, then 30 whose pole lies 0.3 rad off (1.5 m at 5 m: far beyond the gate).
  for (uint64_t k = 0; k < 20; ++k) m.observe(one_observation(k * 100000, 5.0f, 0.0f), e);
  CHECK_FALSE(m.quality().degraded);
  for (uint64_t k = 20; k < 50; ++k) m.observe(one_observation(k * 100000, 5.0f, 0.3f), e);
  const est::TrackQuality& q = m.quality();
  CHECK(q.degraded);
  CHECK(q.episodes == 1);
  CHECK(q.scans_degraded > 0);
  // The 10-observation average falls below one half after about 7 bad scans (0.9^7 = 0.48).
  CHECK(q.first_degraded_us >= 20u * 100000u);
  CHECK(q.first_degraded_us <= 28u * 100000u);
  CHECK(q.min_explained_ratio < 0.1);
  // Good scans again: the average climbs back and the episode ends (it stays counted).
  for (uint64_t k = 50; k < 80; ++k) m.observe(one_observation(k * 100000, 5.0f, 0.0f), e);
  CHECK_FALSE(m.quality().degraded);
  CHECK(m.quality().episodes == 1);
}

TEST_CASE("track monitor: not judged where no confirmed landmark is expected in view") {
  est::TrackMonitor m(config());
  est::Estimate e = estimate_with_pole();
  e.map[0].x_m = -5.0f;  // behind the scanner (180 degree field of view ahead)
  for (uint64_t k = 0; k < 20; ++k) m.observe(one_observation(k * 100000, 3.0f, 0.0f), e);
  CHECK_FALSE(m.quality().judged);
  CHECK(m.quality().scans_counted == 0);
  // A fresh track is not flagged by its first unexplained sightings: judged only once a window's
  // worth of observations is in.
  est::TrackMonitor fresh(config());
  const est::Estimate ahead = estimate_with_pole();
  for (uint64_t k = 0; k < 9; ++k) fresh.observe(one_observation(k * 100000, 5.0f, 0.3f), ahead);
  CHECK(fresh.quality().judged);
  CHECK_FALSE(fresh.quality().degraded);
  CHECK(fresh.quality().episodes == 0);
}
