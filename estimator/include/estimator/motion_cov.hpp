// estimator/motion_cov.hpp: the covariance of the robot's motion since the last measurement
// update, for FastSLAM 2.0's proposal (docs/fastslam2.md).
//
// FastSLAM 2.0 moves its particles without noise between updates and draws each particle's pose
// at the update from the motion prior combined with the scan's observations. The prior's
// covariance depends only on the inputs, not on a particle, when it is written in the robot frame
// at the current time: a pose error e = (ex, ey, etheta) of that frame becomes, after an
// increment (t, phi) (translation t in the old robot frame, rotation phi),
//   e' = F e + G n,  F = [R(phi)^T  R(phi)^T J t; 0 0 1],  J = [0 -1; 1 0],
// with n the input noise and G its Jacobian seen from the new frame. Each particle turns it into
// the world frame with its own heading (particle_steps.hpp, fastslam2_update_oriented).
//
// Host code, double precision, shared by both backends: the same inputs give the same bits.
#pragma once

#include <cmath>

#include "estimator/config.hpp"
#include "estimator/motion_model.hpp"

namespace poleslam::estimator {

class MotionCovariance {
 public:
  MotionCovariance() { reset(); }

  void reset() {
    for (auto& row : q_)
      for (double& v : row) v = 0.0;
    travel_m_ = 0.0;
    turn_rad_ = 0.0;
  }

  /// Adds one wheel input (rotation increments after the gear ratio).
  void add_wheels(float left_rad, float right_rad, const RobotGeometry& g, const MotionNoise& n) {
    const double r = g.wheel_radius_m;
    const double b = g.track_width_m;
    const double ds = r * (static_cast<double>(left_rad) + right_rad) * 0.5;
    const double phi = r * (static_cast<double>(right_rad) - left_rad) / b;
    // d(ds, phi)/d(left, right)
    const double dds[2] = {0.5 * r, 0.5 * r};
    const double dphi[2] = {-r / b, r / b};
    const double sl = wheel_sigma(left_rad, n);
    const double sr = wheel_sigma(right_rad, n);
    const double var[2] = {sl * sl, sr * sr};
    add(ds, phi, dds, dphi, var);
  }

  /// Adds one twist input held for dt (perturb_twist's sigmas, drawn once per input).
  void add_twist(float v_mps, float w_radps, float dt_s, const MotionNoise& n) {
    const double sv = n.twist_v_rel * std::fabs(v_mps) + n.twist_v_abs_mps;
    const double sw = n.twist_w_rel * std::fabs(w_radps) + n.twist_w_per_v * std::fabs(v_mps) +
                      n.twist_w_abs_radps;
    const double dt = dt_s;
    const double dds[2] = {dt, 0.0};
    const double dphi[2] = {0.0, dt};
    const double var[2] = {sv * sv, sw * sw};
    add(static_cast<double>(v_mps) * dt, static_cast<double>(w_radps) * dt, dds, dphi, var);
  }

  /// Packed (xx, xy, xt, yy, yt, tt), robot frame, m^2, m rad, rad^2.
  void packed(float* out) const {
    out[0] = static_cast<float>(q_[0][0]);
    out[1] = static_cast<float>(q_[0][1]);
    out[2] = static_cast<float>(q_[0][2]);
    out[3] = static_cast<float>(q_[1][1]);
    out[4] = static_cast<float>(q_[1][2]);
    out[5] = static_cast<float>(q_[2][2]);
  }

  /// Distance driven and heading turned since the last reset (absolute values summed).
  double travel_m() const { return travel_m_; }
  double turn_rad() const { return turn_rad_; }

  /// FastSLAM 2.0 draws the motion at the next update; beyond 1 m or 0.5 rad of motion without
  /// one (a gap in the scans) both backends spread the particles at once (particle_diffuse with
  /// this covariance, then reset()), so that the linearised prior stays small.
  bool prior_too_long() const { return travel_m_ > 1.0 || turn_rad_ > 0.5; }

 private:
  /// One increment of length ds along an arc turning by phi, its noise mapped from two inputs
  /// with Jacobians d(ds)/d(in) = dds, d(phi)/d(in) = dphi and variances var.
  void add(double ds, double phi, const double* dds, const double* dphi, const double* var) {
    const double h = 0.5 * phi;
    const double ch = std::cos(h);
    const double sh = std::sin(h);
    // Translation in the old frame (the chord, to first order: ds along the mid heading).
    const double tx = ds * ch;
    const double ty = ds * sh;
    const double cp = std::cos(phi);
    const double sp = std::sin(phi);
    // F = [R^T, R^T J t; 0 0 1] with R = R(phi), J t = (-ty, tx).
    const double f[3][3] = {
        {cp, sp, cp * -ty + sp * tx}, {-sp, cp, -sp * -ty + cp * tx}, {0.0, 0.0, 1.0}};
    // G: d(tx, ty, phi)/d(in) in the old frame, then rotated into the new one.
    double g[3][2];
    for (int i = 0; i < 2; ++i) {
      const double dtx = dds[i] * ch - ds * sh * 0.5 * dphi[i];
      const double dty = dds[i] * sh + ds * ch * 0.5 * dphi[i];
      g[0][i] = cp * dtx + sp * dty;
      g[1][i] = -sp * dtx + cp * dty;
      g[2][i] = dphi[i];
    }
    double fq[3][3];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        double acc = 0.0;
        for (int k = 0; k < 3; ++k) acc += f[i][k] * q_[k][j];
        fq[i][j] = acc;
      }
    double next[3][3];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        double acc = 0.0;
        for (int k = 0; k < 3; ++k) acc += fq[i][k] * f[j][k];
        acc += g[i][0] * var[0] * g[j][0] + g[i][1] * var[1] * g[j][1];
        next[i][j] = acc;
      }
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) q_[i][j] = 0.5 * (next[i][j] + next[j][i]);
    travel_m_ += std::fabs(ds);
    turn_rad_ += std::fabs(phi);
  }

  double q_[3][3];
  double travel_m_ = 0.0;
  double turn_rad_ = 0.0;
};

}  // namespace poleslam::estimator
