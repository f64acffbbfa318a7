// estimator/odometry_calibration.hpp: the odometry's scale errors, learnt from the filter's own
// estimate while it runs.
//
// Why: a wheel radius or track width off by 1 % (tyre wear, a load, a nominal value from a data
// sheet) is an error of the same sign in every input. The motion noise is zero-mean: set to cover
// slip, it leaves such a bias uncovered, and the filter then bends its map to agree with the
// biased odometry (on a 40-pole site, 1 % of radius error took the pose error from 4 to 50 cm).
// Set wide enough to cover the bias, the noise costs accuracy everywhere else.
//
// How: the motion between two moments is known twice, from the raw inputs (dead reckoning of the
// window, in the frame of its start) and from the filter (the most likely particle's pose at both
// ends, which the poles keep right). Each window of `window_m` travelled adds to two least-squares
// fits through the origin: estimated displacement = k_s x odometry displacement, estimated turn =
// k_theta x odometry turn, with old windows forgotten geometrically. Once enough has been seen
// (5 windows of travel, 1 rad of turning), the inputs are scaled by k_s (distance) and
// k_theta (rotation) before the filter uses them, each within 1 +- max_rel. The fits compare
// against the raw inputs, so the factors estimate the whole error, not the rest of it.
//
// Host code shared by both backends; it reads the best particle's pose (bit for bit the same on
// both), so the same inputs give the same factors.
#pragma once

#include <cmath>
#include <cstdint>

#include "estimator/angle.hpp"
#include "estimator/config.hpp"
#include "estimator/types.hpp"

namespace poleslam::estimator {

class OdometryCalibrator {
 public:
  void configure(const OdometryCalibrationParams& p) {
    params_ = p;
    reset();
  }

  /// Forgets everything (the factors return to 1); the next observe() opens a window.
  void reset() {
    scale_ = 1.0;
    turn_ = 1.0;
    s_xy_ = s_xx_ = t_xy_ = t_xx_ = 0.0;
    evidence_m_ = 0.0;
    open_ = false;
  }

  /// Wheel increments with the current factors applied (the distance and the rotation they
  /// imply are scaled separately), and the raw ones added to the window's dead reckoning.
  void correct_wheels(float left_rad, float right_rad, const RobotGeometry& g, float* left_out,
                      float* right_out) {
    const double ds = g.wheel_radius_m * (static_cast<double>(left_rad) + right_rad) * 0.5;
    const double dth = g.wheel_radius_m * (static_cast<double>(right_rad) - left_rad) /
                       g.track_width_m;
    dead_reckon(ds, dth);
    if (scale_ == 1.0 && turn_ == 1.0) {
      *left_out = left_rad;
      *right_out = right_rad;
      return;
    }
    const double ds_c = ds * scale_;
    const double dth_c = dth * turn_;
    const double half = 0.5 * dth_c * g.track_width_m;
    *left_out = static_cast<float>((ds_c - half) / g.wheel_radius_m);
    *right_out = static_cast<float>((ds_c + half) / g.wheel_radius_m);
  }

  /// The same for a twist held for dt.
  void correct_twist(float v_mps, float w_radps, float dt_s, float* v_out, float* w_out) {
    dead_reckon(static_cast<double>(v_mps) * dt_s, static_cast<double>(w_radps) * dt_s);
    *v_out = static_cast<float>(v_mps * scale_);
    *w_out = static_cast<float>(w_radps * turn_);
  }

  /// After an update: the most likely particle's pose. Closes the window once it is long enough
  /// and updates the factors.
  void observe(const Pose2& best) {
    if (!params_.enabled) return;
    if (!open_) {
      open(best);
      return;
    }
    if (travel_m_ < params_.window_m) return;
    // Both displacements in the window's start frame (of the estimate, and of the odometry).
    const double c = std::cos(start_.theta_rad);
    const double s = std::sin(start_.theta_rad);
    const double ex = best.x_m - start_.x_m;
    const double ey = best.y_m - start_.y_m;
    const double dx = c * ex + s * ey;
    const double dy = -s * ex + c * ey;
    const double dth = wrap_angle(static_cast<double>(best.theta_rad) - start_.theta_rad);
    constexpr double kForget = 0.95;  // per window: about the last 20 windows count
    s_xy_ = kForget * s_xy_ + dx * ox_ + dy * oy_;
    s_xx_ = kForget * s_xx_ + ox_ * ox_ + oy_ * oy_;
    t_xy_ = kForget * t_xy_ + dth * oth_;
    t_xx_ = kForget * t_xx_ + oth_ * oth_;
    const double lo = 1.0 - params_.max_rel;
    const double hi = 1.0 + params_.max_rel;
    const double min_xx = 5.0 * params_.window_m * params_.window_m * 0.5;
    if (evidence_m_ >= 5.0 * params_.window_m && s_xx_ > min_xx) {
      scale_ = clamp(s_xy_ / s_xx_, lo, hi);
    }
    if (t_xx_ > 1.0) turn_ = clamp(t_xy_ / t_xx_, lo, hi);
    open(best);
  }

  /// Drops the open window unused (the estimate at its start or now is no reference: a
  /// localiser still searching); the fits and the factors stay. The next observe() opens one.
  void discard_window() { open_ = false; }

  /// The factors applied to the inputs (1 until enough has been seen, or when disabled).
  double distance_scale() const { return scale_; }
  double turn_scale() const { return turn_; }

  /// How uncertain the factors still are, as a relative sd: prior_rel at the start, shrinking as
  /// travel accumulates (prior_rel / sqrt(1 + travel / 20 m)). The motion model adds it to its
  /// proportional noise (with_uncertainty), so that the filter follows its poles rather than the
  /// biased odometry until the calibration has caught up.
  double uncertainty_rel() const {
    if (!params_.enabled) return 0.0;
    return params_.prior_rel / std::sqrt(1.0 + evidence_m_ / 20.0);
  }

  /// `n` with the factors' uncertainty added to its proportional terms (root sum square).
  MotionNoise with_uncertainty(const MotionNoise& n) const {
    const double u = uncertainty_rel();
    if (u == 0.0) return n;
    MotionNoise m = n;
    m.wheel_rel_sigma = static_cast<float>(std::sqrt(double(n.wheel_rel_sigma) * n.wheel_rel_sigma + u * u));
    m.twist_v_rel = static_cast<float>(std::sqrt(double(n.twist_v_rel) * n.twist_v_rel + u * u));
    m.twist_w_rel = static_cast<float>(std::sqrt(double(n.twist_w_rel) * n.twist_w_rel + u * u));
    return m;
  }

 private:
  static double clamp(double v, double lo, double hi) { return v < lo ? lo : (v > hi ? hi : v); }

  void open(const Pose2& at) {
    start_ = at;
    ox_ = oy_ = oth_ = 0.0;
    travel_m_ = 0.0;
    open_ = true;
  }

  void dead_reckon(double ds, double dth) {
    if (!params_.enabled || !open_) return;
    const double h = oth_ + 0.5 * dth;
    ox_ += ds * std::cos(h);
    oy_ += ds * std::sin(h);
    oth_ += dth;
    travel_m_ += std::fabs(ds);
    evidence_m_ += std::fabs(ds);
  }

  OdometryCalibrationParams params_{};
  double scale_ = 1.0;
  double turn_ = 1.0;
  // Least-squares sums (forgotten geometrically per window) and the travel they cover.
  double s_xy_ = 0.0, s_xx_ = 0.0, t_xy_ = 0.0, t_xx_ = 0.0;
  double evidence_m_ = 0.0;
  // The open window: the estimate at its start and the raw dead reckoning since, in its frame.
  bool open_ = false;
  Pose2 start_{};
  double ox_ = 0.0, oy_ = 0.0, oth_ = 0.0;
  double travel_m_ = 0.0;
};

}  // namespace poleslam::estimator
