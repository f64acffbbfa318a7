// estimator/motion_model.hpp: differential-drive motion, deterministic part and noisy sample.
#pragma once

#include <cmath>

#include "estimator/angle.hpp"
#include "estimator/config.hpp"
#include "estimator/fast_math.hpp"
#include "estimator/hd.hpp"
#include "estimator/types.hpp"

namespace poleslam::estimator {

/// Exact constant-curvature arc: travel `ds_m` along an arc that turns by `dtheta_rad`.
/// The chord has length 2 (ds/dtheta) sin(dtheta/2) = ds sin(h)/h (h = dtheta/2) and points
/// along theta + h. For |h| < 0.05 rad (every step of a robot at wheel-encoder rates) the series
/// 1 - h^2/6 + h^4/120 - h^6/5040 replaces sin(h)/h: its error, below h^8/9! < 1e-16, is far
/// under float resolution, and it saves a sine and a division per particle.
PS_HD_INLINE Pose2 motion_arc(const Pose2& p, float ds_m, float dtheta_rad) {
  const float half = 0.5f * dtheta_rad;
  float chord;
  if (fabsf(half) < 0.05f) {
    const float h2 = half * half;
    chord = ds_m * (1.0f - h2 * (1.0f / 6.0f - h2 * (1.0f / 120.0f - h2 * (1.0f / 5040.0f))));
  } else {
    float sh;
    float ch;
    ps_sincos(half, &sh, &ch);
    chord = ds_m * sh / half;
  }
  const float heading = p.theta_rad + half;
  float s;
  float c;
  ps_sincos(heading, &s, &c);
  Pose2 out;
  out.x_m = p.x_m + chord * c;
  out.y_m = p.y_m + chord * s;
  out.theta_rad = wrap_angle(p.theta_rad + dtheta_rad);
  return out;
}

/// Wheel rotations -> travelled distance and heading change (thesis section 3.2):
/// S = R (phi_r + phi_l) / 2,  phi = R (phi_r - phi_l) / L.
PS_HD_INLINE void wheels_to_motion(float left_rad, float right_rad, const RobotGeometry& g,
                                   float* ds_m, float* dtheta_rad) {
  *ds_m = g.wheel_radius_m * (right_rad + left_rad) * 0.5f;
  *dtheta_rad = g.wheel_radius_m * (right_rad - left_rad) / g.track_width_m;
}

/// The thesis's pose update: midpoint heading with the full distance S (not the chord),
/// x += S cos(theta + phi/2), y += S sin(theta + phi/2), theta += phi.
PS_HD_INLINE Pose2 motion_thesis(const Pose2& p, float ds_m, float dtheta_rad) {
  const float heading = p.theta_rad + 0.5f * dtheta_rad;
  float s;
  float c;
  ps_sincos(heading, &s, &c);
  Pose2 out;
  out.x_m = p.x_m + ds_m * c;
  out.y_m = p.y_m + ds_m * s;
  out.theta_rad = wrap_angle(p.theta_rad + dtheta_rad);
  return out;
}

/// The sd of a wheel rotation increment phi (MotionNoise): sqrt(rw^2 |phi| + (rel phi)^2 + abs^2).
/// The first term is a random walk (slip that is new in every increment: its variance grows with
/// the rotation, so the spread per metre is the same whether increments are summed between scans
/// or applied one by one); the second is proportional (a calibration error, or the thesis's
/// model); the third is a floor per increment.
PS_HD_INLINE float wheel_sigma(float phi, const MotionNoise& n) {
  const float a = fabsf(phi);
  return sqrtf(n.wheel_rw_sigma * n.wheel_rw_sigma * a +
               n.wheel_rel_sigma * n.wheel_rel_sigma * a * a +
               n.wheel_abs_sigma_rad * n.wheel_abs_sigma_rad);
}

/// Noisy wheel rotations: each wheel gets N(0,1) * wheel_sigma(rotation) added. (The thesis
/// multiplied its sigma by the signed rotation; the magnitude is the same distribution.)
PS_HD_INLINE void perturb_wheels(float left_rad, float right_rad, const MotionNoise& n,
                                 float n_left, float n_right, float* left_out, float* right_out) {
  *left_out = left_rad + n_left * wheel_sigma(left_rad, n);
  *right_out = right_rad + n_right * wheel_sigma(right_rad, n);
}

/// Noisy twist: sigma_v = a_v |v| + b_v and sigma_w = a_w |w| + c |v| + b_w, drawn once per
/// input and held over its dt (so, as with wheel noise, the spread per metre depends on the
/// input rate; docs/fastslam1.md gives the tuning rule).
PS_HD_INLINE void perturb_twist(float v, float w, const MotionNoise& n, float n_v, float n_w,
                                float* v_out, float* w_out) {
  const float sv = n.twist_v_rel * fabsf(v) + n.twist_v_abs_mps;
  const float sw = n.twist_w_rel * fabsf(w) + n.twist_w_per_v * fabsf(v) + n.twist_w_abs_radps;
  *v_out = v + n_v * sv;
  *w_out = w + n_w * sw;
}

}  // namespace poleslam::estimator
