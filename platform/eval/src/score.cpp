// Scoring against ground truth (definitions in score.hpp and docs/scoring.md).
#include "eval/score.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>

#include "units/angle.hpp"

namespace poleslam::eval {

using units::wrap_angle;

Point2 Rigid2::apply(Point2 p) const {
  const double c = std::cos(theta_rad), s = std::sin(theta_rad);
  return Point2{c * p.x_m - s * p.y_m + tx_m, s * p.x_m + c * p.y_m + ty_m};
}

TimedPose Rigid2::apply(const TimedPose& p) const {
  const Point2 q = apply(Point2{p.x_m, p.y_m});
  return TimedPose{p.stamp_us, q.x_m, q.y_m, wrap_angle(p.theta_rad + theta_rad)};
}

Rigid2 align_rigid(const std::vector<Point2>& from, const std::vector<Point2>& to) {
  Rigid2 r;
  const size_t n = std::min(from.size(), to.size());
  if (n == 0) return r;
  double fx = 0, fy = 0, gx = 0, gy = 0;
  for (size_t i = 0; i < n; ++i) {
    fx += from[i].x_m;
    fy += from[i].y_m;
    gx += to[i].x_m;
    gy += to[i].y_m;
  }
  fx /= static_cast<double>(n);
  fy /= static_cast<double>(n);
  gx /= static_cast<double>(n);
  gy /= static_cast<double>(n);
  // Minimising sum |R a_i + t - b_i|^2 over the centred points: the optimal angle maximises
  // sum b_i . (R a_i) = cos(th) * S_dot + sin(th) * S_cross.
  double s_dot = 0.0, s_cross = 0.0;
  for (size_t i = 0; i < n; ++i) {
    const double ax = from[i].x_m - fx, ay = from[i].y_m - fy;
    const double bx = to[i].x_m - gx, by = to[i].y_m - gy;
    s_dot += ax * bx + ay * by;
    s_cross += ax * by - ay * bx;
  }
  r.theta_rad = (n >= 2 && (s_dot != 0.0 || s_cross != 0.0)) ? std::atan2(s_cross, s_dot) : 0.0;
  const double c = std::cos(r.theta_rad), s = std::sin(r.theta_rad);
  r.tx_m = gx - (c * fx - s * fy);
  r.ty_m = gy - (s * fx + c * fy);
  return r;
}

std::vector<PosePair> pair_by_time(const std::vector<TimedPose>& truth,
                                   const std::vector<TimedPose>& estimate,
                                   uint64_t max_extrapolation_us) {
  std::vector<PosePair> out;
  if (truth.empty()) return out;
  size_t j = 0;
  for (const TimedPose& e : estimate) {
    if (e.stamp_us <= truth.front().stamp_us) {
      if (truth.front().stamp_us - e.stamp_us <= max_extrapolation_us)
        out.push_back(PosePair{e, truth.front()});
      continue;
    }
    if (e.stamp_us >= truth.back().stamp_us) {
      if (e.stamp_us - truth.back().stamp_us <= max_extrapolation_us)
        out.push_back(PosePair{e, truth.back()});
      continue;
    }
    // Estimates are usually in time order: move forward, but restart if one goes back.
    if (j >= truth.size() || truth[j].stamp_us > e.stamp_us) j = 0;
    while (j + 1 < truth.size() && truth[j + 1].stamp_us <= e.stamp_us) ++j;
    const TimedPose& a = truth[j];
    const TimedPose& b = truth[std::min(j + 1, truth.size() - 1)];
    TimedPose t = a;
    t.stamp_us = e.stamp_us;
    if (b.stamp_us > a.stamp_us) {
      const double f = static_cast<double>(e.stamp_us - a.stamp_us) /
                       static_cast<double>(b.stamp_us - a.stamp_us);
      t.x_m = a.x_m + f * (b.x_m - a.x_m);
      t.y_m = a.y_m + f * (b.y_m - a.y_m);
      t.theta_rad = wrap_angle(a.theta_rad + f * wrap_angle(b.theta_rad - a.theta_rad));
    }
    out.push_back(PosePair{e, t});
  }
  return out;
}

TrajectoryScore score_trajectory(const std::vector<PosePair>& pairs) {
  TrajectoryScore s;
  s.count = static_cast<int64_t>(pairs.size());
  if (pairs.empty()) return s;
  std::vector<Point2> from, to;
  from.reserve(pairs.size());
  to.reserve(pairs.size());
  double se = 0.0, sh = 0.0;
  for (const PosePair& p : pairs) {
    const double dx = p.est.x_m - p.truth.x_m, dy = p.est.y_m - p.truth.y_m;
    const double e2 = dx * dx + dy * dy;
    se += e2;
    s.max_error_m = std::max(s.max_error_m, std::sqrt(e2));
    const double dh = wrap_angle(p.est.theta_rad - p.truth.theta_rad);
    sh += dh * dh;
    from.push_back(Point2{p.est.x_m, p.est.y_m});
    to.push_back(Point2{p.truth.x_m, p.truth.y_m});
  }
  const double n = static_cast<double>(pairs.size());
  s.pose_rmse_m = std::sqrt(se / n);
  s.heading_rmse_rad = std::sqrt(sh / n);
  {
    const PosePair& last = pairs.back();
    s.final_error_m = std::hypot(last.est.x_m - last.truth.x_m, last.est.y_m - last.truth.y_m);
  }
  s.alignment = align_rigid(from, to);
  double sa = 0.0, sha = 0.0;
  for (const PosePair& p : pairs) {
    const TimedPose a = s.alignment.apply(p.est);
    const double dx = a.x_m - p.truth.x_m, dy = a.y_m - p.truth.y_m;
    sa += dx * dx + dy * dy;
    const double dh = wrap_angle(a.theta_rad - p.truth.theta_rad);
    sha += dh * dh;
  }
  s.pose_rmse_aligned_m = std::sqrt(sa / n);
  s.heading_rmse_aligned_rad = std::sqrt(sha / n);
  return s;
}

MapScore score_map(const std::vector<TrueLandmark>& truth, const std::vector<EstLandmark>& est,
                   const Rigid2* alignment, double match_radius_m) {
  MapScore m;
  m.landmarks_true = static_cast<int32_t>(truth.size());
  m.landmarks_estimated = static_cast<int32_t>(est.size());
  m.match.assign(truth.size(), -1);
  std::vector<Point2> e;
  e.reserve(est.size());
  for (const EstLandmark& l : est) {
    const Point2 p{l.x_m, l.y_m};
    e.push_back(alignment ? alignment->apply(p) : p);
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (truth.empty() || e.empty()) {
    m.map_rmse_m = nan;
  } else {
    double s = 0.0;
    for (const TrueLandmark& t : truth) {
      double best = std::numeric_limits<double>::infinity();
      for (const Point2& p : e) best = std::min(best, std::hypot(p.x_m - t.x_m, p.y_m - t.y_m));
      s += best * best;
    }
    m.map_rmse_m = std::sqrt(s / static_cast<double>(truth.size()));
  }
  // One-to-one matching: all pairs within the radius, closest first (ties by index, so the
  // result does not depend on sort stability).
  std::vector<std::tuple<double, size_t, size_t>> cand;
  for (size_t i = 0; i < truth.size(); ++i)
    for (size_t j = 0; j < e.size(); ++j) {
      const double d = std::hypot(e[j].x_m - truth[i].x_m, e[j].y_m - truth[i].y_m);
      if (d <= match_radius_m) cand.emplace_back(d, i, j);
    }
  std::sort(cand.begin(), cand.end());
  std::vector<bool> est_used(e.size(), false);
  double sm = 0.0;
  for (const auto& c : cand) {
    const size_t i = std::get<1>(c), j = std::get<2>(c);
    if (m.match[i] >= 0 || est_used[j]) continue;
    m.match[i] = static_cast<int32_t>(j);
    est_used[j] = true;
    ++m.landmarks_found;
    sm += std::get<0>(c) * std::get<0>(c);
  }
  m.landmarks_spurious = m.landmarks_estimated - m.landmarks_found;
  m.matched_rmse_m = m.landmarks_found > 0 ? std::sqrt(sm / m.landmarks_found) : nan;
  return m;
}

std::vector<TrueLandmark> landmarks_in_view(const std::vector<TrueLandmark>& truth,
                                            const std::vector<PosePair>& pairs,
                                            const estimator::SensorModel& sensor,
                                            int32_t* never_in_view) {
  if (never_in_view != nullptr) *never_in_view = 0;
  if (pairs.empty()) return truth;
  const double max2 = static_cast<double>(sensor.max_range_m) * sensor.max_range_m;
  const double min2 = static_cast<double>(sensor.min_range_m) * sensor.min_range_m;
  const double half_fov = 0.5 * static_cast<double>(sensor.fov_rad);
  std::vector<bool> seen(truth.size(), false);
  size_t remaining = truth.size();
  for (const PosePair& pp : pairs) {
    if (remaining == 0) break;
    const TimedPose& t = pp.truth;
    const double c = std::cos(t.theta_rad), s = std::sin(t.theta_rad);
    const double sx = t.x_m + c * sensor.mount_x_m - s * sensor.mount_y_m;
    const double sy = t.y_m + s * sensor.mount_x_m + c * sensor.mount_y_m;
    const double sth = t.theta_rad + sensor.mount_yaw_rad;
    for (size_t i = 0; i < truth.size(); ++i) {
      if (seen[i]) continue;
      const double dx = truth[i].x_m - sx, dy = truth[i].y_m - sy;
      const double r2 = dx * dx + dy * dy;
      if (r2 > max2 || r2 < min2) continue;
      const double b = wrap_angle(std::atan2(dy, dx) - sth);
      if (std::fabs(b) > half_fov) continue;
      seen[i] = true;
      --remaining;
    }
  }
  std::vector<TrueLandmark> out;
  for (size_t i = 0; i < truth.size(); ++i) {
    if (seen[i]) {
      out.push_back(truth[i]);
    } else if (never_in_view != nullptr) {
      ++*never_in_view;
    }
  }
  return out;
}

std::vector<EstLandmark> landmarks_from(const estimator::Estimate& e) {
  std::vector<EstLandmark> out;
  const int32_t n = std::max(0, std::min(e.landmark_count, estimator::kMaxLandmarks));
  for (int32_t i = 0; i < n; ++i) {
    const estimator::MapLandmark& l = e.map[i];
    out.push_back(EstLandmark{l.x_m, l.y_m, l.cov_xx, l.cov_xy, l.cov_yy, l.id});
  }
  return out;
}

std::vector<EstLandmark> reported_map(const estimator::Filter& filter) {
  // The site map holds every confirmed pole (the best particle's slots hold only those around
  // it when the site has more poles than slots); without one, the best particle's map.
  const estimator::SiteMap& site = filter.site_map();
  if (site.capacity() == 0) return landmarks_from(filter.estimate());
  std::vector<EstLandmark> out;
  for (int32_t i = 0; i < site.count(); ++i) {
    const estimator::SiteLandmark& l = site.at(i);
    out.push_back(EstLandmark{l.x_m, l.y_m, l.cov_xx, l.cov_xy, l.cov_yy, l.id});
  }
  return out;
}

Rigid2 register_map(const std::vector<TrueLandmark>& truth, const std::vector<EstLandmark>& est,
                    const Rigid2& initial, double max_match_m) {
  Rigid2 t = initial;
  std::vector<int32_t> last;
  for (int round = 0; round < 20; ++round) {
    const MapScore m = score_map(truth, est, &t, max_match_m);
    if (m.match == last) break;
    std::vector<Point2> from, to;
    for (size_t i = 0; i < truth.size(); ++i) {
      if (m.match[i] < 0) continue;
      const EstLandmark& e = est[static_cast<size_t>(m.match[i])];
      from.push_back(Point2{e.x_m, e.y_m});
      to.push_back(Point2{truth[i].x_m, truth[i].y_m});
    }
    if (from.size() < 2) return t;
    t = align_rigid(from, to);
    last = m.match;
  }
  return t;
}

}  // namespace poleslam::eval
