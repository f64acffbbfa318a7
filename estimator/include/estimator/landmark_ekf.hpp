// estimator/landmark_ekf.hpp: range-bearing measurement model and the 2x2 landmark EKF.
//
// Closed-form 2x2 algebra (Eigen's inverse()/determinant() do not link in device code, and a
// 2x2 needs no library). Observations are in the robot frame: z = (range, bearing) of the
// landmark from the robot centre, bearing from the robot's x axis.
#pragma once

#include <cmath>

#include "estimator/angle.hpp"
#include "estimator/fast_math.hpp"
#include "estimator/hd.hpp"
#include "estimator/types.hpp"

namespace poleslam::estimator {

/// Symmetric 2x2 matrix [a b; b c].
struct Sym2 {
  float a, b, c;
};

/// General 2x2 matrix [m00 m01; m10 m11].
struct Mat2 {
  float m00, m01, m10, m11;
};

PS_HD_INLINE float det(const Sym2& s) {
  return s.a * s.c - s.b * s.b;
}

/// Inverse of a symmetric positive-definite 2x2. @return false when singular.
PS_HD_INLINE bool inverse(const Sym2& s, Sym2* out) {
  const float d = det(s);
  if (!(d > 0.0f)) return false;
  const float inv = 1.0f / d;
  *out = Sym2{s.c * inv, -s.b * inv, s.a * inv};
  return true;
}

/// M S M^T for symmetric S.
PS_HD_INLINE Sym2 congruence(const Mat2& m, const Sym2& s) {
  // T = M S
  const float t00 = m.m00 * s.a + m.m01 * s.b;
  const float t01 = m.m00 * s.b + m.m01 * s.c;
  const float t10 = m.m10 * s.a + m.m11 * s.b;
  const float t11 = m.m10 * s.b + m.m11 * s.c;
  return Sym2{t00 * m.m00 + t01 * m.m01, t00 * m.m10 + t01 * m.m11, t10 * m.m10 + t11 * m.m11};
}

/// Quadratic form v^T S v.
PS_HD_INLINE float quad(const Sym2& s, float v0, float v1) {
  return s.a * v0 * v0 + 2.0f * s.b * v0 * v1 + s.c * v1 * v1;
}

/// Predicted observation of landmark (lx, ly) from `pose`, with the Jacobian of z w.r.t. the
/// landmark position (H_lm). @return false when the landmark sits on the robot centre.
PS_HD_INLINE bool predict_observation(const Pose2& pose, float lx, float ly, float* range_m,
                                      float* bearing_rad, Mat2* h_lm) {
  const float dx = lx - pose.x_m;
  const float dy = ly - pose.y_m;
  const float q = dx * dx + dy * dy;
  if (!(q > 1e-12f)) {
    *range_m = 0.0f;
    *bearing_rad = 0.0f;
    return false;
  }
  const float r = sqrtf(q);
  *range_m = r;
  *bearing_rad = wrap_angle(atan2f(dy, dx) - pose.theta_rad);
  if (h_lm != nullptr) {
    *h_lm = Mat2{dx / r, dy / r, -dy / q, dx / q};
  }
  return true;
}

/// Landmark position from an observation taken at `pose` along the world direction
/// (cos_phi, sin_phi), and the Jacobian of the position w.r.t. (range, bearing): used to
/// initialise a new landmark's covariance as G R G^T.
PS_HD_INLINE void invert_observation_dir(const Pose2& pose, float range_m, float cos_phi,
                                         float sin_phi, float* lx, float* ly, Mat2* g) {
  *lx = pose.x_m + range_m * cos_phi;
  *ly = pose.y_m + range_m * sin_phi;
  if (g != nullptr) *g = Mat2{cos_phi, -range_m * sin_phi, sin_phi, range_m * cos_phi};
}

/// The same from the bearing (one sincos).
PS_HD_INLINE void invert_observation(const Pose2& pose, float range_m, float bearing_rad, float* lx,
                                     float* ly, Mat2* g) {
  const float phi = pose.theta_rad + bearing_rad;
  float s;
  float c;
  ps_sincos(phi, &s, &c);
  invert_observation_dir(pose, range_m, c, s, lx, ly, g);
}

/// Innovation of observation z against prediction zhat, bearing wrapped.
PS_HD_INLINE void innovation(float z_r, float z_b, float zhat_r, float zhat_b, float* nu_r,
                             float* nu_b) {
  *nu_r = z_r - zhat_r;
  *nu_b = wrap_angle(z_b - zhat_b);
}

/// EKF update of one landmark (mean m, covariance P) with innovation nu, Jacobian H and
/// innovation covariance S = H P H^T + R (already computed for gating). Joseph-free form
/// P' = P - K S K^T, then symmetrised by construction (Sym2). @return false if S is singular.
PS_HD_INLINE void ekf_update_with_inverse(float* mx, float* my, Sym2* p, const Mat2& h,
                                          const Sym2& s, const Sym2& s_inv, float nu_r, float nu_b);

PS_HD_INLINE bool ekf_update(float* mx, float* my, Sym2* p, const Mat2& h, const Sym2& s,
                             float nu_r, float nu_b) {
  Sym2 s_inv;
  if (!inverse(s, &s_inv)) return false;
  ekf_update_with_inverse(mx, my, p, h, s, s_inv, nu_r, nu_b);
  return true;
}

/// The EKF step as a pure function: the mean correction (dmx, dmy) = K nu and the posterior
/// covariance P - K S K^T, with K = P H^T S^-1 for a known S^-1. Written with selects, not
/// branches, so that a loop over many candidate pairs vectorises (the association runs it for
/// every gated pair in one pass).
PS_HD_INLINE Sym2 ekf_posterior(const Sym2& p, const Mat2& h, const Sym2& s, const Sym2& s_inv,
                                float nu_r, float nu_b, float* dmx, float* dmy) {
  // P H^T (2x2, general)
  const float pht00 = p.a * h.m00 + p.b * h.m01;
  const float pht01 = p.a * h.m10 + p.b * h.m11;
  const float pht10 = p.b * h.m00 + p.c * h.m01;
  const float pht11 = p.b * h.m10 + p.c * h.m11;
  // K = P H^T S^-1
  const Mat2 k{pht00 * s_inv.a + pht01 * s_inv.b, pht00 * s_inv.b + pht01 * s_inv.c,
               pht10 * s_inv.a + pht11 * s_inv.b, pht10 * s_inv.b + pht11 * s_inv.c};
  *dmx = k.m00 * nu_r + k.m01 * nu_b;
  *dmy = k.m10 * nu_r + k.m11 * nu_b;
  const Sym2 kskt = congruence(k, s);
  Sym2 np{p.a - kskt.a, p.b - kskt.b, p.c - kskt.c};
  // Guard against loss of positive definiteness from float round-off.
  const float floor_var = 1e-10f;
  np.a = np.a < floor_var ? floor_var : np.a;
  np.c = np.c < floor_var ? floor_var : np.c;
  const float max_b = 0.999f * sqrtf(np.a * np.c);
  const bool clamp = np.b * np.b > 0.998f * np.a * np.c;
  np.b = clamp ? copysignf(max_b, np.b) : np.b;  // clamp implies np.b != 0
  return np;
}

/// The same update applied in place, when S^-1 is already known.
PS_HD_INLINE void ekf_update_with_inverse(float* mx, float* my, Sym2* p, const Mat2& h,
                                          const Sym2& s, const Sym2& s_inv, float nu_r,
                                          float nu_b) {
  float dmx;
  float dmy;
  *p = ekf_posterior(*p, h, s, s_inv, nu_r, nu_b, &dmx, &dmy);
  *mx += dmx;
  *my += dmy;
}

/// log N(nu; 0, S) given S^-1 and det S: -0.5 d2 - log(2 pi) - 0.5 log det S.
PS_HD_INLINE float gaussian_log_likelihood(float d2, float det_s) {
  return -0.5f * d2 - 1.8378770664093453f - 0.5f * logf(det_s);
}

}  // namespace poleslam::estimator
