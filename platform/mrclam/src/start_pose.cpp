#include "mrclam/start_pose.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <vector>

#include "estimator/motion_model.hpp"
#include "eval/score.hpp"
#include "units/angle.hpp"

namespace poleslam::mrclam {

namespace {

struct Sighting {
  eval::Point2 in_start;  ///< the landmark in the start frame (dead reckoning + observation)
  eval::Point2 truth;     ///< the landmark's true position
};

double residual(const eval::Rigid2& t, const Sighting& s) {
  const eval::Point2 p = t.apply(s.in_start);
  return std::hypot(p.x_m - s.truth.x_m, p.y_m - s.truth.y_m);
}

eval::Rigid2 fit(const std::vector<Sighting>& s) {
  std::vector<eval::Point2> from, to;
  for (const Sighting& x : s) {
    from.push_back(x.in_start);
    to.push_back(x.truth);
  }
  return eval::align_rigid(from, to);
}

}  // namespace

bool fit_start_pose(const DatasetOptions& options, double window_s, StartPoseFit* out,
                    std::string* error) {
  DatasetOptions o = options;
  o.known_ids = true;
  o.emit_settings = false;
  o.groundtruth_file = "none";
  DatasetReader reader;
  if (!reader.open(o, error)) return false;
  std::map<int32_t, eval::Point2> truth;
  for (const LandmarkTruth& l : reader.landmarks()) truth[l.subject] = {l.x_m, l.y_m};

  // Dead reckoning in the start frame (the start pose is the origin), held twist as the runner
  // applies it.
  estimator::Pose2 pose{};
  bool have_twist = false;
  double twist_t = 0.0, v = 0.0, w = 0.0;
  auto advance = [&](double t) {
    if (have_twist && t > twist_t) {
      const float dt = static_cast<float>(t - twist_t);
      pose = estimator::motion_arc(pose, static_cast<float>(v) * dt, static_cast<float>(w) * dt);
      twist_t = t;
    }
  };
  std::vector<Sighting> sightings;
  const uint64_t window_us = static_cast<uint64_t>(std::llround(window_s * 1e6));
  logio::Record r;
  for (;;) {
    const logio::ReadStatus st = reader.next(&r, error);
    if (st == logio::ReadStatus::kError) return false;
    if (st == logio::ReadStatus::kEnd) break;
    if (r.type == logio::RecordType::kTwist) {
      if (r.twist.t_s * 1e6 > static_cast<double>(window_us)) break;
      advance(r.twist.t_s);
      have_twist = true;
      twist_t = r.twist.t_s;
      v = r.twist.v_mps;
      w = r.twist.omega_radps;
    } else if (r.type == logio::RecordType::kScan) {
      if (r.scan.stamp_us > window_us) break;
      advance(r.scan_t_s);
      for (int32_t k = 0; k < r.scan.count; ++k) {
        const estimator::Observation& ob = r.scan.obs[k];
        const auto lm = truth.find(ob.known_id);
        if (lm == truth.end()) continue;  // clutter
        const double a = pose.theta_rad + ob.bearing_rad;
        sightings.push_back(
            Sighting{{pose.x_m + ob.range_m * std::cos(a), pose.y_m + ob.range_m * std::sin(a)},
                     lm->second});
      }
    }
  }
  auto distinct = [&](const std::vector<Sighting>& s) {
    std::vector<std::pair<double, double>> seen;
    for (const Sighting& x : s) seen.emplace_back(x.truth.x_m, x.truth.y_m);
    std::sort(seen.begin(), seen.end());
    return static_cast<int32_t>(std::unique(seen.begin(), seen.end()) - seen.begin());
  };
  if (distinct(sightings) < 2) {
    *error = "mrclam: robot " + std::to_string(options.robot) + ": fewer than two landmarks seen" +
             " in the first " + std::to_string(window_s) + " s: no start pose";
    return false;
  }
  eval::Rigid2 t = fit(sightings);
  std::vector<double> res;
  for (const Sighting& s : sightings) res.push_back(residual(t, s));
  std::vector<double> sorted = res;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double limit = 3.0 * sorted[sorted.size() / 2];
  std::vector<Sighting> kept;
  for (size_t i = 0; i < sightings.size(); ++i) {
    if (res[i] <= limit) kept.push_back(sightings[i]);
  }
  if (distinct(kept) >= 2) t = fit(kept);
  double ss = 0.0;
  for (const Sighting& s : kept) ss += residual(t, s) * residual(t, s);
  out->pose = estimator::Pose2{static_cast<float>(t.tx_m), static_cast<float>(t.ty_m),
                               static_cast<float>(units::wrap_angle(t.theta_rad))};
  out->window_s = window_s;
  out->detections = static_cast<int32_t>(kept.size());
  out->landmarks = distinct(kept);
  out->rejected = static_cast<int32_t>(sightings.size() - kept.size());
  out->rms_residual_m = kept.empty() ? 0.0 : std::sqrt(ss / static_cast<double>(kept.size()));
  return true;
}

}  // namespace poleslam::mrclam
