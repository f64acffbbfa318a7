// Noise statistics of a MRCLAM robot against its ground truth (stats.hpp, docs/mrclam.md).
#include "mrclam/stats.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "estimator/config.hpp"
#include "units/angle.hpp"

namespace poleslam::mrclam {

namespace {

using units::kPi;
/// Variance floors of the window fits: the truth's own error (docs: ~2 mm rms position).
constexpr double kHeadingFloorRad2 = 1e-6;
constexpr double kAlongFloorM2 = 1e-5;


struct Pose {
  double x = 0.0, y = 0.0, th = 0.0;
};
struct TimedPose {
  uint64_t t_us = 0;
  Pose p;
};
struct Twist {
  uint64_t t_us = 0;
  double v = 0.0, w = 0.0;
};

Spread spread_of(std::vector<double> v) {
  Spread s;
  s.n = static_cast<int64_t>(v.size());
  if (v.empty()) return s;
  double sum = 0.0;
  for (double x : v) sum += x;
  s.mean = sum / static_cast<double>(v.size());
  double ss = 0.0;
  for (double x : v) ss += (x - s.mean) * (x - s.mean);
  s.sd = v.size() > 1 ? std::sqrt(ss / static_cast<double>(v.size() - 1)) : 0.0;
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + mid, v.end());
  s.median = v[mid];
  for (double& x : v) x = std::fabs(x - s.median);
  std::nth_element(v.begin(), v.begin() + mid, v.end());
  s.robust_sd = 1.4826 * v[mid];
  return s;
}

/// Exact constant-curvature step (double precision; the filter's motion_arc in float).
Pose arc(const Pose& p, double ds, double dth) {
  const double h = 0.5 * dth;
  const double chord = std::fabs(h) < 1e-9 ? ds : ds * std::sin(h) / h;
  return Pose{p.x + chord * std::cos(p.th + h), p.y + chord * std::sin(p.th + h), units::wrap_angle(p.th + dth)};
}

struct Data {
  std::vector<Twist> twists;
  std::vector<estimator::Scan> scans;
  std::vector<TimedPose> truth;
  uint64_t max_truth_gap_us = 0;

  bool truth_at(uint64_t t, Pose* out) const {
    auto it = std::lower_bound(truth.begin(), truth.end(), t,
                               [](const TimedPose& a, uint64_t b) { return a.t_us < b; });
    if (it == truth.end()) return false;
    if (it->t_us == t) {
      *out = it->p;
      return true;
    }
    if (it == truth.begin()) return false;
    const TimedPose& b = *it;
    const TimedPose& a = *(it - 1);
    if (b.t_us - a.t_us > max_truth_gap_us) return false;
    const double f = static_cast<double>(t - a.t_us) / static_cast<double>(b.t_us - a.t_us);
    out->x = a.p.x + f * (b.p.x - a.p.x);
    out->y = a.p.y + f * (b.p.y - a.p.y);
    out->th = units::wrap_angle(a.p.th + f * units::wrap_angle(b.p.th - a.p.th));
    return true;
  }

  /// Index of the twist in force at t (the last one at or before t), or -1.
  int64_t twist_index(uint64_t t) const {
    auto it = std::upper_bound(twists.begin(), twists.end(), t,
                               [](uint64_t a, const Twist& b) { return a < b.t_us; });
    return static_cast<int64_t>(it - twists.begin()) - 1;
  }
};

bool load(const DatasetOptions& options, Data* d, DatasetReader* reader, std::string* error) {
  DatasetOptions o = options;
  o.known_ids = true;
  o.emit_settings = false;
  if (!reader->open(o, error)) return false;
  if (reader->groundtruth_path().empty()) {
    *error = "mrclam-stats: robot " + std::to_string(options.robot) + " has no ground truth";
    return false;
  }
  logio::Record r;
  for (;;) {
    const logio::ReadStatus st = reader->next(&r, error);
    if (st == logio::ReadStatus::kError) return false;
    if (st == logio::ReadStatus::kEnd) break;
    switch (r.type) {
      case logio::RecordType::kTwist:
        d->twists.push_back(
            Twist{logio::seconds_to_us(r.twist.t_s), r.twist.v_mps, r.twist.omega_radps});
        break;
      case logio::RecordType::kScan:
        d->scans.push_back(r.scan);
        break;
      case logio::RecordType::kTruth:
        d->truth.push_back(TimedPose{logio::seconds_to_us(r.truth.t_s),
                                     Pose{r.truth.x_m, r.truth.y_m, r.truth.theta_rad}});
        break;
      default:
        break;
    }
  }
  return true;
}

/// One detection with what the truth predicts for it.
struct Detection {
  double range = 0.0, bearing = 0.0;
  double dr = 0.0, db = 0.0;  ///< measured - predicted
  double true_range = 0.0;
  double w_cmd = 0.0;
  Pose pose;
  double lx = 0.0, ly = 0.0;
};

void predict(const Pose& p, double mx, double my, double myaw, double lx, double ly, double* r,
             double* b) {
  const double c = std::cos(p.th), s = std::sin(p.th);
  const double cx = p.x + c * mx - s * my;
  const double cy = p.y + s * mx + c * my;
  *r = std::hypot(lx - cx, ly - cy);
  *b = units::wrap_angle(std::atan2(ly - cy, lx - cx) - p.th - myaw);
}

/// Solves the 3x3 system a x = b (Cramer). false when singular.
bool solve3(const double a[3][3], const double b[3], double x[3]) {
  auto det = [](const double m[3][3]) {
    return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
           m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
           m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
  };
  const double d = det(a);
  if (!(std::fabs(d) > 1e-300)) return false;
  for (int k = 0; k < 3; ++k) {
    double m[3][3];
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) m[i][j] = (j == k) ? b[i] : a[i][j];
    }
    x[k] = det(m) / d;
  }
  return true;
}

void fit_mount(const std::vector<Detection>& in, double sr, double sb, MeasurementStats* m) {
  double p[3] = {0.0, 0.0, 0.0};
  auto residuals = [&](const double q[3], const Detection& d, double* er, double* eb) {
    double r = 0.0, b = 0.0;
    predict(d.pose, q[0], q[1], q[2], d.lx, d.ly, &r, &b);
    *er = (d.range - r) / sr;
    *eb = units::wrap_angle(d.bearing - b) / sb;
  };
  for (int iter = 0; iter < 10; ++iter) {
    double jtj[3][3] = {}, jte[3] = {};
    for (const Detection& d : in) {
      double er = 0.0, eb = 0.0;
      residuals(p, d, &er, &eb);
      double jr[3], jb[3];
      for (int k = 0; k < 3; ++k) {
        double q[3] = {p[0], p[1], p[2]};
        q[k] += 1e-6;
        double er2 = 0.0, eb2 = 0.0;
        residuals(q, d, &er2, &eb2);
        jr[k] = (er2 - er) / 1e-6;
        jb[k] = (eb2 - eb) / 1e-6;
      }
      for (int i = 0; i < 3; ++i) {
        jte[i] -= jr[i] * er + jb[i] * eb;
        for (int j = 0; j < 3; ++j) jtj[i][j] += jr[i] * jr[j] + jb[i] * jb[j];
      }
    }
    double step[3];
    if (!solve3(jtj, jte, step)) break;
    for (int k = 0; k < 3; ++k) p[k] += step[k];
    if (std::fabs(step[0]) + std::fabs(step[1]) + std::fabs(step[2]) < 1e-9) break;
  }
  m->mount_x_m = p[0];
  m->mount_y_m = p[1];
  m->mount_yaw_rad = p[2];
  std::vector<double> rr, bb;
  for (const Detection& d : in) {
    double r = 0.0, b = 0.0;
    predict(d.pose, p[0], p[1], p[2], d.lx, d.ly, &r, &b);
    rr.push_back(d.range - r);
    bb.push_back(units::wrap_angle(d.bearing - b));
  }
  m->mount_range_sd_m = spread_of(rr).sd;
  m->mount_bearing_sd_rad = spread_of(bb).sd;
}

void measurement_stats(const Data& d, const std::vector<LandmarkTruth>& landmarks,
                       const StatsOptions& opt, MeasurementStats* m) {
  std::map<int32_t, const LandmarkTruth*> by_id;
  for (const LandmarkTruth& l : landmarks) by_id[l.subject] = &l;
  std::vector<Detection> all;
  const int nr = static_cast<int>(std::ceil(opt.view_max_range_m / opt.range_bin_m));
  const int nb = static_cast<int>(std::ceil(opt.view_half_angle_rad / opt.bearing_bin_rad));
  m->detection_by_range.assign(nr, DetectionBin{});
  m->detection_by_bearing.assign(nb, DetectionBin{});
  for (int i = 0; i < nr; ++i) {
    m->detection_by_range[i].lo = i * opt.range_bin_m;
    m->detection_by_range[i].hi = (i + 1) * opt.range_bin_m;
  }
  for (int i = 0; i < nb; ++i) {
    m->detection_by_bearing[i].lo = i * opt.bearing_bin_rad;
    m->detection_by_bearing[i].hi = (i + 1) * opt.bearing_bin_rad;
  }
  for (const estimator::Scan& s : d.scans) {
    Pose p;
    if (!d.truth_at(s.stamp_us, &p)) continue;
    const int64_t ti = d.twist_index(s.stamp_us);
    const double w_cmd = ti >= 0 ? d.twists[ti].w : 0.0;
    for (int32_t k = 0; k < s.count; ++k) {
      const estimator::Observation& o = s.obs[k];
      const auto it = by_id.find(o.known_id);
      if (it == by_id.end()) continue;
      Detection det;
      det.range = o.range_m;
      det.bearing = o.bearing_rad;
      double r = 0.0, b = 0.0;
      predict(p, 0.0, 0.0, 0.0, it->second->x_m, it->second->y_m, &r, &b);
      det.dr = det.range - r;
      det.db = units::wrap_angle(det.bearing - b);
      det.true_range = r;
      det.w_cmd = w_cmd;
      det.pose = p;
      det.lx = it->second->x_m;
      det.ly = it->second->y_m;
      all.push_back(det);
      m->max_range_m = std::max(m->max_range_m, det.range);
      m->max_abs_bearing_rad = std::max(m->max_abs_bearing_rad, std::fabs(det.bearing));
    }
    for (const LandmarkTruth& l : landmarks) {
      double r = 0.0, b = 0.0;
      predict(p, 0.0, 0.0, 0.0, l.x_m, l.y_m, &r, &b);
      if (std::fabs(b) > opt.view_half_angle_rad || r >= opt.view_max_range_m) continue;
      bool seen = false;
      for (int32_t k = 0; k < s.count; ++k) seen = seen || s.obs[k].known_id == l.subject;
      DetectionBin& br =
          m->detection_by_range[std::min(nr - 1, static_cast<int>(r / opt.range_bin_m))];
      DetectionBin& bb = m->detection_by_bearing[std::min(
          nb - 1, static_cast<int>(std::fabs(b) / opt.bearing_bin_rad))];
      br.in_view++;
      bb.in_view++;
      if (seen) {
        br.detected++;
        bb.detected++;
      }
    }
  }
  m->detections = static_cast<int64_t>(all.size());
  std::vector<double> dr, db;
  for (const Detection& x : all) {
    dr.push_back(x.dr);
    db.push_back(x.db);
  }
  m->range_all_m = spread_of(dr);
  m->bearing_all_rad = spread_of(db);
  std::vector<Detection> in;
  for (const Detection& x : all) {
    const bool out =
        std::fabs(x.dr - m->range_all_m.median) > opt.outlier_sd * m->range_all_m.robust_sd ||
        std::fabs(x.db - m->bearing_all_rad.median) > opt.outlier_sd * m->bearing_all_rad.robust_sd;
    if (!out) in.push_back(x);
  }
  m->outliers = m->detections - static_cast<int64_t>(in.size());
  dr.clear();
  db.clear();
  for (const Detection& x : in) {
    dr.push_back(x.dr);
    db.push_back(x.db);
  }
  m->range_m = spread_of(dr);
  m->bearing_rad = spread_of(db);

  const int bins = static_cast<int>(std::ceil(opt.view_max_range_m / opt.range_bin_m));
  std::vector<std::vector<double>> br(bins), bb(bins);
  for (const Detection& x : in) {
    const int k = std::min(bins - 1, static_cast<int>(x.true_range / opt.range_bin_m));
    br[k].push_back(x.dr);
    bb[k].push_back(x.db);
  }
  double sw = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (int k = 0; k < bins; ++k) {
    if (br[k].empty()) continue;
    ResidualBin b;
    b.lo = k * opt.range_bin_m;
    b.hi = (k + 1) * opt.range_bin_m;
    b.range_m = spread_of(br[k]);
    b.bearing_rad = spread_of(bb[k]);
    m->by_range.push_back(b);
    if (b.range_m.n >= 30) {
      const double w = static_cast<double>(b.range_m.n);
      const double x = 0.5 * (b.lo + b.hi);
      sw += w;
      sx += w * x;
      sy += w * b.range_m.sd;
      sxx += w * x * x;
      sxy += w * x * b.range_m.sd;
    }
  }
  const double den = sw * sxx - sx * sx;
  if (den > 0.0) {
    m->range_sd_per_m = (sw * sxy - sx * sy) / den;
    m->range_sd_intercept_m = (sy - m->range_sd_per_m * sx) / sw;
  }
  fit_mount(in, std::max(m->range_m.sd, 1e-3), std::max(m->bearing_rad.sd, 1e-4), m);

  // Clock offset: bearing residual against the commanded turn rate.
  double mw = 0.0, mb = 0.0;
  for (const Detection& x : in) {
    mw += x.w_cmd;
    mb += x.db;
  }
  const double n = static_cast<double>(in.size());
  if (n > 2) {
    mw /= n;
    mb /= n;
    double sww = 0.0, swb = 0.0;
    for (const Detection& x : in) {
      sww += (x.w_cmd - mw) * (x.w_cmd - mw);
      swb += (x.w_cmd - mw) * (x.db - mb);
    }
    if (sww > 0.0) {
      m->clock_offset_s = swb / sww;
      double se = 0.0;
      for (const Detection& x : in) {
        const double e = x.db - mb - m->clock_offset_s * (x.w_cmd - mw);
        se += e * e;
      }
      m->clock_offset_se_s = std::sqrt(se / (n - 2) / sww);
    }
  }
}

/// One window: dead reckoning of the commanded twist from the truth pose at t0 to t1.
struct Window {
  double e_heading = 0.0, e_along = 0.0, e_lateral = 0.0, e_position = 0.0;
  double distance = 0.0, rotation = 0.0, signed_rotation = 0.0, time = 0.0;
  // Sums for the held-per-input noise model's variance (docs: sigma per input held over dt).
  double s_ww = 0.0, s_vv = 0.0, s_wv = 0.0, s_w = 0.0, s_v = 0.0, s_1 = 0.0;
};

bool run_window(const Data& d, uint64_t t0, uint64_t t1, Window* w) {
  Pose start, end;
  if (!d.truth_at(t0, &start) || !d.truth_at(t1, &end)) return false;
  int64_t i = d.twist_index(t0);
  if (i < 0) return false;
  Pose p = start;
  uint64_t t = t0;
  while (t < t1 && i < static_cast<int64_t>(d.twists.size())) {
    const uint64_t next =
        (i + 1 < static_cast<int64_t>(d.twists.size())) ? d.twists[i + 1].t_us : t1;
    const uint64_t until = std::min(next, t1);
    if (until > t) {
      const double dt = static_cast<double>(until - t) * 1e-6;
      const double v = d.twists[i].v, om = d.twists[i].w;
      p = arc(p, v * dt, om * dt);
      w->distance += std::fabs(v) * dt;
      w->rotation += std::fabs(om) * dt;
      w->signed_rotation += om * dt;
      w->s_ww += om * om * dt * dt;
      w->s_vv += v * v * dt * dt;
      w->s_wv += std::fabs(om * v) * dt * dt;
      w->s_w += std::fabs(om) * dt * dt;
      w->s_v += std::fabs(v) * dt * dt;
      w->s_1 += dt * dt;
      t = until;
    }
    ++i;
  }
  w->time = static_cast<double>(t1 - t0) * 1e-6;
  w->e_heading = units::wrap_angle(p.th - end.th);
  const double ex = p.x - end.x, ey = p.y - end.y;
  w->e_position = std::hypot(ex, ey);
  double ux = end.x - start.x, uy = end.y - start.y;
  const double len = std::hypot(ux, uy);
  if (len > 0.05) {
    ux /= len;
    uy /= len;
  } else {
    ux = std::cos(end.th);
    uy = std::sin(end.th);
  }
  w->e_along = ex * ux + ey * uy;
  w->e_lateral = -ex * uy + ey * ux;
  return true;
}

/// Negative log likelihood (up to constants) of errors e under variances v.
double nll(const std::vector<double>& e2, const std::vector<double>& v) {
  double s = 0.0;
  for (size_t k = 0; k < e2.size(); ++k) s += e2[k] / v[k] + std::log(v[k]);
  return s;
}

/// Minimises f over (a, c) >= 0: a log grid, then shrinking coordinate steps.
template <class F>
void minimise2(F f, double a_lo, double a_hi, double c_lo, double c_hi, double* a, double* c) {
  double best = std::numeric_limits<double>::infinity();
  const int n = 40;
  for (int i = 0; i <= n; ++i) {
    const double ai = i == 0 ? 0.0 : a_lo * std::pow(a_hi / a_lo, (i - 1) / double(n - 1));
    for (int j = 0; j <= n; ++j) {
      const double cj = j == 0 ? 0.0 : c_lo * std::pow(c_hi / c_lo, (j - 1) / double(n - 1));
      const double v = f(ai, cj);
      if (v < best) {
        best = v;
        *a = ai;
        *c = cj;
      }
    }
  }
  double step = 0.3;  // in log units
  for (int it = 0; it < 60 && step > 1e-4; ++it) {
    bool moved = false;
    for (int dim = 0; dim < 2; ++dim) {
      for (int sgn = -1; sgn <= 1; sgn += 2) {
        double na = *a, nc = *c;
        double& x = dim == 0 ? na : nc;
        const double lo = dim == 0 ? a_lo : c_lo;
        x = x <= 0.0 ? (sgn > 0 ? lo : 0.0) : x * std::exp(sgn * step);
        const double v = f(na, nc);
        if (v < best) {
          best = v;
          *a = na;
          *c = nc;
          moved = true;
        }
      }
    }
    if (!moved) step *= 0.5;
  }
}

/// Least squares y = b1 x1 + b2 x2 (no intercept). false when singular.
bool lsq2(const std::vector<double>& x1, const std::vector<double>& x2,
          const std::vector<double>& y, double* b1, double* b2) {
  double a11 = 0, a12 = 0, a22 = 0, r1 = 0, r2 = 0;
  for (size_t k = 0; k < y.size(); ++k) {
    a11 += x1[k] * x1[k];
    a12 += x1[k] * x2[k];
    a22 += x2[k] * x2[k];
    r1 += x1[k] * y[k];
    r2 += x2[k] * y[k];
  }
  const double det = a11 * a22 - a12 * a12;
  if (!(std::fabs(det) > 1e-300)) return false;
  *b1 = (r1 * a22 - r2 * a12) / det;
  *b2 = (a11 * r2 - a12 * r1) / det;
  return true;
}

/// Least squares y = b x (no intercept); 0 when x is all zero.
double lsq1(const std::vector<double>& x, const std::vector<double>& y) {
  double sxx = 0.0, sxy = 0.0;
  for (size_t k = 0; k < y.size(); ++k) {
    sxx += x[k] * x[k];
    sxy += x[k] * y[k];
  }
  return sxx > 0.0 ? sxy / sxx : 0.0;
}

double rms(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x * x;
  return v.empty() ? 0.0 : std::sqrt(s / static_cast<double>(v.size()));
}

std::vector<Window> windows_of(const Data& d, double length_s) {
  std::vector<Window> out;
  if (d.twists.empty() || d.truth.empty()) return out;
  const uint64_t len = static_cast<uint64_t>(std::llround(length_s * 1e6));
  const uint64_t step = len / 2;
  const uint64_t end = std::min(d.twists.back().t_us, d.truth.back().t_us);
  for (uint64_t t0 = d.twists.front().t_us; t0 + len <= end; t0 += step) {
    Window w;
    if (run_window(d, t0, t0 + len, &w)) out.push_back(w);
  }
  return out;
}

/// The windows' fields as columns, for the fits.
struct Columns {
  std::vector<double> heading, along, lateral, position, heading2, along2;
  std::vector<double> distance, rotation, signed_rotation, time;
};

Columns columns_of(const std::vector<Window>& ws) {
  Columns c;
  for (const Window& w : ws) {
    c.heading.push_back(w.e_heading);
    c.along.push_back(w.e_along);
    c.lateral.push_back(w.e_lateral);
    c.position.push_back(w.e_position);
    c.heading2.push_back(w.e_heading * w.e_heading);
    c.along2.push_back(w.e_along * w.e_along);
    c.distance.push_back(w.distance);
    c.rotation.push_back(w.rotation);
    c.signed_rotation.push_back(w.signed_rotation);
    c.time.push_back(w.time);
  }
  return c;
}

double mean(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}

/// MotionStats::command_lag_s: the commanded turn rate against the truth's, over delays.
void command_lag(const Data& d, MotionStats* m) {
  if (d.twists.size() < 2 || d.truth.size() < 2) return;
  const uint64_t grid = 50000, half = 50000;
  std::vector<uint64_t> t;
  std::vector<double> rate;
  const uint64_t end = std::min(d.twists.back().t_us, d.truth.back().t_us);
  for (uint64_t s = d.truth.front().t_us + half; s + half <= end; s += grid) {
    Pose a, b;
    if (!d.truth_at(s - half, &a) || !d.truth_at(s + half, &b)) continue;
    t.push_back(s);
    rate.push_back(units::wrap_angle(b.th - a.th) / (2e-6 * static_cast<double>(half)));
  }
  if (t.empty()) return;
  double best = -1.0;
  for (int k = 0; k <= 50; ++k) {
    const uint64_t lag = static_cast<uint64_t>(k) * 10000;
    double s2 = 0.0;
    int64_t n = 0;
    for (size_t i = 0; i < t.size(); ++i) {
      if (t[i] < lag) continue;
      const int64_t j = d.twist_index(t[i] - lag);
      if (j < 0) continue;
      const double e = rate[i] - d.twists[static_cast<size_t>(j)].w;
      s2 += e * e;
      ++n;
    }
    if (n == 0) continue;
    const double r = std::sqrt(s2 / static_cast<double>(n));
    if (k == 0) m->command_no_lag_rms_radps = r;
    if (best < 0.0 || r < best) {
      best = r;
      m->command_lag_s = static_cast<double>(lag) * 1e-6;
      m->command_lag_rms_radps = r;
    }
  }
}

void motion_stats(const Data& d, const StatsOptions& opt, MotionStats* m) {
  command_lag(d, m);
  estimator::MotionNoise defaults;
  m->twist_w_abs_radps = defaults.twist_w_abs_radps;
  m->twist_v_abs_mps = defaults.twist_v_abs_mps;
  m->inputs = static_cast<int64_t>(d.twists.size());
  double s_dt = 0.0, s_dt2 = 0.0;
  for (size_t i = 0; i + 1 < d.twists.size(); ++i) {
    const double dt = static_cast<double>(d.twists[i + 1].t_us - d.twists[i].t_us) * 1e-6;
    s_dt += dt;
    s_dt2 += dt * dt;
    m->distance_m += std::fabs(d.twists[i].v) * dt;
    m->rotation_rad += std::fabs(d.twists[i].w) * dt;
  }
  m->duration_s = s_dt;
  if (d.twists.size() > 1) m->mean_dt_s = s_dt / static_cast<double>(d.twists.size() - 1);
  if (s_dt > 0.0) m->effective_dt_s = s_dt2 / s_dt;

  for (double length : opt.windows_s) {
    const std::vector<Window> ws = windows_of(d, length);
    if (ws.empty()) continue;
    DriftWindow r;
    r.window_s = length;
    r.windows = static_cast<int64_t>(ws.size());
    const Columns col = columns_of(ws);
    r.mean_distance_m = mean(col.distance);
    r.mean_rotation_rad = mean(col.rotation);
    r.heading_rms_rad = rms(col.heading);
    r.along_rms_m = rms(col.along);
    r.lateral_rms_m = rms(col.lateral);
    r.position_rms_m = rms(col.position);
    std::vector<double> abs_h;
    for (double e : col.heading) abs_h.push_back(std::fabs(e));
    std::sort(abs_h.begin(), abs_h.end());
    r.heading_p95_rad = abs_h[std::min(abs_h.size() - 1, abs_h.size() * 95 / 100)];
    // Heading: sigma_w = a |w| + c |v| + b (b fixed), held over each input's dt.
    const double b = m->twist_w_abs_radps;
    std::vector<double> var(ws.size());
    auto heading_var = [&](double a, double c) {
      for (size_t k = 0; k < ws.size(); ++k) {
        const Window& w = ws[k];
        var[k] = a * a * w.s_ww + c * c * w.s_vv + b * b * w.s_1 + 2 * a * c * w.s_wv +
                 2 * a * b * w.s_w + 2 * c * b * w.s_v + kHeadingFloorRad2;
      }
      return nll(col.heading2, var);
    };
    minimise2(heading_var, 1e-3, 100.0, 1e-3, 1000.0, &r.twist_w_rel, &r.twist_w_per_v_rad_per_m);
    heading_var(r.twist_w_rel, r.twist_w_per_v_rad_per_m);
    double nees = 0.0;
    for (size_t k = 0; k < ws.size(); ++k) nees += col.heading2[k] / var[k];
    r.heading_nees = nees / static_cast<double>(ws.size());
    // Along-track: sigma_v = a_v |v| + b_v (b_v fixed).
    const double bv = m->twist_v_abs_mps;
    auto along_var = [&](double a, double) {
      for (size_t k = 0; k < ws.size(); ++k) {
        const Window& w = ws[k];
        var[k] = a * a * w.s_vv + 2 * a * bv * w.s_v + bv * bv * w.s_1 + kAlongFloorM2;
      }
      return nll(col.along2, var);
    };
    double unused = 0.0;
    minimise2(along_var, 1e-3, 100.0, 1.0, 1.0, &r.twist_v_rel, &unused);
    m->windows.push_back(r);
  }

  // Systematic part and random-walk densities over 10 s windows (or the first length given).
  m->systematic_window_s = 10.0;
  std::vector<Window> ws = windows_of(d, m->systematic_window_s);
  if (ws.size() < 3) return;
  const Columns col = columns_of(ws);
  lsq2(col.signed_rotation, col.time, col.heading, &m->w_gain_error, &m->w_bias_radps);
  m->v_gain_error = lsq1(col.distance, col.along);
  lsq2(col.distance, col.rotation, col.heading2, &m->heading_var_per_m, &m->heading_var_per_rad);
  m->along_var_per_m = lsq1(col.distance, col.along2);
}

}  // namespace

bool compute_stats(const DatasetOptions& options, const StatsOptions& stats_options,
                   DatasetReport* out, std::string* error) {
  Data d;
  d.max_truth_gap_us = static_cast<uint64_t>(std::llround(stats_options.max_truth_gap_s * 1e6));
  DatasetReader reader;
  if (!load(options, &d, &reader, error)) return false;
  *out = DatasetReport{};
  out->robot = options.robot;
  out->groundtruth = reader.groundtruth_path();
  out->adapter = reader.stats();
  measurement_stats(d, reader.landmarks(), stats_options, &out->measurement);
  motion_stats(d, stats_options, &out->motion);
  return true;
}

}  // namespace poleslam::mrclam
