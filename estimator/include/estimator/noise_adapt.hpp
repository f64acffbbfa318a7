// estimator/noise_adapt.hpp: the measurement noise the filter uses, raised when the data says the
// configured one is too small.
//
// Why: a range or bearing sigma set below the sensor's real error makes every gate too tight
// (true poles fall outside it and are mapped again: duplicates), every weight too sharp (the
// particle cloud collapses onto a few members) and every landmark too confident (its estimate
// stops moving). Sensors, extraction and mounting are rarely characterised well on a new site.
//
// How: after each update the most likely particle's matched observations tell how large the
// innovations are against what the filter assumed, once the particle's own pose error is taken
// out by a least-squares pose correction (particle_steps.hpp, pose_info_residuals): the mean of
// the residuals' nu_r^2 / S_rr and nu_b^2 / S_bb is 1 when the noise is right. The log of each
// scale follows the log of that ratio with a time constant of `time_constant_scans` (an exponential
// filter, so one bad scan moves it little), clamped to [1, max_scale]: the filter inflates the
// configured noise, never shrinks it (the best particle is the one that fits this scan best, so its
// innovations understate the real ones; shrinking on them would be overconfidence). Range and
// bearing adapt separately.
//
// Host code shared by both backends (the same arithmetic on the same inputs: deterministic).
#pragma once

#include <cmath>
#include <cstdint>

#include "estimator/config.hpp"
#include "estimator/scan_context.hpp"

namespace poleslam::estimator {

class NoiseAdapter {
 public:
  void configure(const FastSlamParams& p, Mode mode) {
    enabled_ = mode != Mode::kThesis && p.noise_adapt_scans > 0.0f;
    gain_ = enabled_ ? 1.0f / p.noise_adapt_scans : 0.0f;
    max_log_ = 2.0f * std::log(p.noise_adapt_max_scale);
    reset();
  }
  void reset() {
    log_var_range_ = 0.0f;
    log_var_bearing_ = 0.0f;
  }

  /// Feeds the most likely particle's statistics of the update just made (made with scaled()):
  /// residuals after its pose is corrected by least squares (pose_info_residuals), so that the
  /// particle's own pose error does not read as measurement noise. Each component has about
  /// matches - 1.5 degrees of freedom; scans with fewer than 3 matches carry none and are skipped.
  void observe(const ParticleUpdateStats& best) {
    if (!enabled_ || best.matches < 3) return;
    const float dof = static_cast<float>(best.matches) - 1.5f;
    log_var_range_ = step(log_var_range_, best.innov_range2 / dof);
    log_var_bearing_ = step(log_var_bearing_, best.innov_bearing2 / dof);
  }

  /// The factors the configured sigmas are multiplied by (1 = as configured).
  float range_scale() const { return std::exp(0.5f * log_var_range_); }
  float bearing_scale() const { return std::exp(0.5f * log_var_bearing_); }

  /// `base` with the current scales applied to the measurement sigmas.
  UpdateParams scaled(const UpdateParams& base) const {
    UpdateParams u = base;
    if (enabled_) {
      u.sigma_range_m = base.sigma_range_m * range_scale();
      u.sigma_range_rel = base.sigma_range_rel * range_scale();
      u.sigma_bearing_rad = base.sigma_bearing_rad * bearing_scale();
    }
    return u;
  }

 private:
  float step(float log_var, float mean_ratio) const {
    // A ratio of exactly 0 (perfect data) must not drive the log to -inf: 1e-3 is far below 1.
    const float r = mean_ratio > 1e-3f ? mean_ratio : 1e-3f;
    float next = log_var + gain_ * std::log(r);
    next = next < 0.0f ? 0.0f : next;
    return next > max_log_ ? max_log_ : next;
  }

  bool enabled_ = false;
  float gain_ = 0.0f;
  float max_log_ = 0.0f;
  float log_var_range_ = 0.0f;  ///< log of the variance scale
  float log_var_bearing_ = 0.0f;
};

}  // namespace poleslam::estimator
