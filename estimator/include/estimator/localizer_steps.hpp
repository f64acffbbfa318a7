// estimator/localizer_steps.hpp: what one localisation particle does in one step, as plain
// __host__ __device__ functions over a read-only shared map (estimator::Localizer's maths; a GPU
// backend would call the same functions from its kernels).
//
// A localisation particle is a pose and a log weight; the map is shared. Each observation is
// weighed against the map poles near where the particle puts it (a uniform grid finds them
// without scanning the map): the best (smallest Mahalanobis distance) pole within the gate
// gives -d2/2, and nothing gives the outlier floor, so clutter and unmapped poles cost every
// particle the same bounded amount instead of killing the right one.
#pragma once

#include <cmath>
#include <cstdint>

#include "estimator/angle.hpp"
#include "estimator/capacity.hpp"
#include "estimator/config.hpp"
#include "estimator/fast_math.hpp"
#include "estimator/hd.hpp"
#include "estimator/motion_model.hpp"
#include "estimator/rng.hpp"
#include "estimator/scan_context.hpp"
#include "estimator/sensor_pose.hpp"
#include "estimator/types.hpp"

namespace poleslam::estimator {

struct LocParticle {
  Pose2 pose;
  float log_w;  ///< log weight, relative (max over particles kept at 0)
};

/// The shared map as the per-particle code sees it: poles in struct-of-arrays form, sorted by
/// grid cell; cell (ix, iy) holds poles [cell_start[iy nx + ix], cell_start[iy nx + ix + 1]).
/// Cells are at least as wide as the largest gate radius, so the 3 x 3 cells around a point
/// hold every pole that can match it.
struct LocMapView {
  int32_t count;
  const float* x_m;
  const float* y_m;
  const float* pxx;  ///< pole position covariance [m^2]
  const float* pxy;
  const float* pyy;
  const int32_t* cell_start;  ///< nx ny + 1 entries
  float x0_m;                 ///< corner of cell (0, 0)
  float y0_m;
  float inv_cell_m;  ///< 1 / cell width
  int32_t nx;
  int32_t ny;
};

/// `m` on other storage: the same map and grid with its arrays at `x`, `y`, `pxx`, `pxy`, `pyy`
/// and `cells` (the localiser's own, or a copy on a device).
PS_HD_INLINE LocMapView loc_map_on(const LocMapView& m, const float* x, const float* y,
                                   const float* pxx, const float* pxy, const float* pyy,
                                   const int32_t* cells) {
  LocMapView v = m;
  v.x_m = x;
  v.y_m = y;
  v.pxx = pxx;
  v.pxy = pxy;
  v.pyy = pyy;
  v.cell_start = cells;
  return v;
}

/// One scan as localisation weighs it: observations in the scanner frame, Cartesian, with their
/// covariance there (from sigma_range_m, sigma_range_rel and sigma_bearing_rad).
struct LocScan {
  int32_t count;
  float cx_m[kMaxObservations];
  float cy_m[kMaxObservations];
  float range_m[kMaxObservations];
  float sxx[kMaxObservations];  ///< [m^2], scanner frame
  float sxy[kMaxObservations];
  float syy[kMaxObservations];
};

/// Per-step constants of the weighting.
struct LocWeighParams {
  float gate_d2;          ///< -2 outlier_log_likelihood
  float outlier_ll;       ///< LocalisationParams::outlier_log_likelihood
  float extra_var_m2;     ///< isotropic variance added to every observation (annealing)
  float extra_theta_var;  ///< heading variance added (range^2 times this, isotropic)
};

/// Fills the scan's Cartesian form and covariances from a scan context (make_scan_context).
PS_HD_INLINE void loc_scan_from_context(const ScanContext& sc, float sigma_range_m,
                                        float sigma_range_rel, float sigma_bearing_rad,
                                        LocScan* out) {
  out->count = sc.count;
  const float sb2 = sigma_bearing_rad * sigma_bearing_rad;
  for (int32_t j = 0; j < sc.count; ++j) {
    const float r = sc.range_m[j];
    // The SLAM modes' range sd (observation_range_var): a range-proportional part for cameras,
    // 0 for a LIDAR.
    const float sr = sigma_range_m + sigma_range_rel * r;
    const float sr2 = sr * sr;
    const float ux = sc.ux[j];
    const float uy = sc.uy[j];
    const float t2 = r * r * sb2;  // tangential variance
    out->cx_m[j] = sc.cx_m[j];
    out->cy_m[j] = sc.cy_m[j];
    out->range_m[j] = r;
    // sr2 u u^T + t2 v v^T with v = (-uy, ux).
    out->sxx[j] = sr2 * ux * ux + t2 * uy * uy;
    out->sxy[j] = (sr2 - t2) * ux * uy;
    out->syy[j] = sr2 * uy * uy + t2 * ux * ux;
  }
}

/// Particle motion from wheel increments: the SLAM filters' model (perturb_wheels, exact arc)
/// with the noise draw `q` (particle_motion_noise of the same RNG key).
PS_HD_INLINE void loc_apply_wheels(LocParticle* p, float left_rad, float right_rad,
                                   const RobotGeometry& g, const MotionNoise& noise,
                                   const NormalPair& q) {
  float l;
  float r;
  perturb_wheels(left_rad, right_rad, noise, q.n0, q.n1, &l, &r);
  float ds;
  float dth;
  wheels_to_motion(l, r, g, &ds, &dth);
  p->pose = motion_arc(p->pose, ds, dth);
}

/// Particle motion from a body twist held for dt (perturb_twist, exact arc).
PS_HD_INLINE void loc_apply_twist(LocParticle* p, float v_mps, float w_radps, float dt_s,
                                  const MotionNoise& noise, const NormalPair& q) {
  float v;
  float w;
  perturb_twist(v_mps, w_radps, noise, q.n0, q.n1, &v, &w);
  p->pose = motion_arc(p->pose, v * dt_s, w * dt_s);
}

/// Tracking start: `pose` spread by the sigmas (the SLAM filters' particle_init draws).
PS_HD_INLINE void loc_init_around(LocParticle* p, const Pose2& pose, float sigma_xy, float sigma_th,
                                  const RngKey& key) {
  const NormalQuad q = rng_normals4(key, 0);
  p->pose.x_m = pose.x_m + sigma_xy * q.n[0];
  p->pose.y_m = pose.y_m + sigma_xy * q.n[1];
  p->pose.theta_rad = wrap_angle(pose.theta_rad + sigma_th * q.n[2]);
  p->log_w = 0.0f;
}

/// Global start: uniform over [x0, x1] x [y0, y1] and every heading.
PS_HD_INLINE void loc_init_uniform(LocParticle* p, float x0, float y0, float x1, float y1,
                                   const RngKey& key) {
  const r123::Philox4x32::ctr_type r = rng_block(key, 0);
  p->pose.x_m = x0 + (x1 - x0) * u32_to_open01(r.v[0]);
  p->pose.y_m = y0 + (y1 - y0) * u32_to_open01(r.v[1]);
  p->pose.theta_rad = wrap_angle(units::kTwoPiF * u32_to_open01(r.v[2]) - units::kPiF);
  p->log_w = 0.0f;
}

/// Smallest squared Mahalanobis distance of the world point (wx, wy) with covariance
/// (cxx, cxy, cyy) to the map poles in the 3 x 3 cells around it; `limit` if none is nearer.
/// *pole: that pole, -1 for none.
PS_HD_INLINE float loc_nearest_pole(const LocMapView& m, float wx, float wy, float cxx, float cxy,
                                    float cyy, float limit, int32_t* pole) {
  float best = limit;
  *pole = -1;
  const float fx = floorf((wx - m.x0_m) * m.inv_cell_m);
  const float fy = floorf((wy - m.y0_m) * m.inv_cell_m);
  // Far outside the grid (or NaN): no pole can be within a cell of it.
  if (!(fx >= -1.0f && fx <= static_cast<float>(m.nx) && fy >= -1.0f &&
        fy <= static_cast<float>(m.ny))) {
    return best;
  }
  const int32_t ix = static_cast<int32_t>(fx);
  const int32_t iy = static_cast<int32_t>(fy);
  const int32_t xa = ix > 0 ? ix - 1 : 0;
  const int32_t xb = ix + 1 < m.nx - 1 ? ix + 1 : m.nx - 1;
  const int32_t ya = iy > 0 ? iy - 1 : 0;
  const int32_t yb = iy + 1 < m.ny - 1 ? iy + 1 : m.ny - 1;
  for (int32_t cy = ya; cy <= yb; ++cy) {
    // The cells of one row are contiguous in pole order: one range per row.
    const int32_t a = m.cell_start[cy * m.nx + xa];
    const int32_t b = m.cell_start[cy * m.nx + xb + 1];
    for (int32_t k = a; k < b; ++k) {
      const float ex = wx - m.x_m[k];
      const float ey = wy - m.y_m[k];
      const float sxx = cxx + m.pxx[k];
      const float sxy = cxy + m.pxy[k];
      const float syy = cyy + m.pyy[k];
      const float det = sxx * syy - sxy * sxy;
      if (!(det > 0.0f)) continue;
      const float d2 = (syy * ex * ex - 2.0f * sxy * ex * ey + sxx * ey * ey) / det;
      if (d2 < best) {
        best = d2;
        *pole = k;
      }
    }
  }
  return best;
}

/// Log likelihood of the scan for a robot at `pose`: the sum over observations of
/// max(-d2 / 2, outlier_ll), d2 the smallest Mahalanobis distance to a map pole. *matched: how
/// many observations found a pole within the gate.
PS_HD_INLINE float loc_scan_log_likelihood(const Pose2& pose, const LocScan& sc,
                                           const LocMapView& m, const UpdateParams& u,
                                           const LocWeighParams& w, int32_t* matched) {
  float s;
  float c;
  ps_sincos(pose.theta_rad, &s, &c);
  const SensorPose sp = sensor_pose(pose, c, s, u);
  float ll = 0.0f;
  int32_t hits = 0;
  for (int32_t j = 0; j < sc.count; ++j) {
    const float ox = sc.cx_m[j];
    const float oy = sc.cy_m[j];
    const float wx = sp.x_m + sp.c * ox - sp.s * oy;
    const float wy = sp.y_m + sp.s * ox + sp.c * oy;
    // R S R^T for the scanner's rotation R, plus the isotropic widening.
    const float a = sc.sxx[j];
    const float b = sc.sxy[j];
    const float d = sc.syy[j];
    const float cc = sp.c * sp.c;
    const float ss = sp.s * sp.s;
    const float cs = sp.c * sp.s;
    const float iso = w.extra_var_m2 + sc.range_m[j] * sc.range_m[j] * w.extra_theta_var;
    const float cxx = cc * a - 2.0f * cs * b + ss * d + iso;
    const float cxy = cs * (a - d) + (cc - ss) * b;
    const float cyy = ss * a + 2.0f * cs * b + cc * d + iso;
    int32_t pole;
    const float d2 = loc_nearest_pole(m, wx, wy, cxx, cxy, cyy, w.gate_d2, &pole);
    if (pole >= 0) {
      ++hits;
      ll += -0.5f * d2;
    } else {
      ll += w.outlier_ll;
    }
  }
  *matched = hits;
  return ll;
}

}  // namespace poleslam::estimator
