// platform/capi/session.hpp: one filter behind a C handle, shared by libpoleslam.so and
// libpoleslam_thesis.so. Turns the C calls into estimator calls and estimator statuses into the
// C interface's codes (poleslam.h), keeping the last error as text.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "estimator/config.hpp"
#include "estimator/filter.hpp"
#include "poleslam/poleslam.h"

namespace poleslam::capi {

/// Applies settings text ("NAME=VALUE" items separated by newlines, ';' or ','; blank items and
/// '#' lines ignored) to *cfg and *backend. @return POLESLAM_OK or POLESLAM_E_CONFIG (*error).
int apply_settings_text(const char* text, estimator::FilterConfig* cfg, std::string* backend,
                        std::string* error);

class Session {
 public:
  /// `base`: the configuration the text is applied on (defaults, or the thesis's robot).
  /// @return a POLESLAM_* status; error() says why on failure.
  int init(const char* config_text, const estimator::FilterConfig& base);

  int reset(double x_m, double y_m, double theta_rad);
  int predict_wheels(uint64_t stamp_us, double left_rad, double right_rad);
  int predict_twist(uint64_t stamp_us, double v_mps, double omega_radps, double dt_s);
  int update(uint64_t stamp_us, const poleslam_observation* obs, int32_t count);
  /// Update from thesis-style pairs {bearing_rad, range} with range in `range_scale` metres.
  int update_pairs(uint64_t stamp_us, const float* pairs, int32_t count, float range_scale);

  int get_pose(double pose[3], double cov[9], uint64_t* stamp_us) const;
  int get_map(poleslam_landmark* out, int32_t capacity, int32_t* total) const;
  int get_stats(poleslam_stats* out) const;
  int save_map(const char* path) const;
  /// Localisation only on the map file at `path` (estimator::Localizer, CPU): tracking from the
  /// current pose estimate, or global when the handle's config says loc_global_start. On any
  /// failure the filter carries on as it was.
  int load_map(const char* path);

  bool ready() const { return filter_ != nullptr; }
  const char* error() const { return error_.c_str(); }
  void clear_error() const { error_.clear(); }
  /// Records a failure. @return status.
  int fail(int status, const std::string& why) const;

 private:
  int from_estimator(estimator::Status s, const char* what) const;
  int run_update(uint64_t stamp_us, int32_t dropped);

  std::unique_ptr<estimator::Filter> filter_;
  estimator::FilterConfig config_{};  ///< the handle's settings (a localiser starts from them)
  std::string backend_ = "cpu";       ///< `backend` of the settings: a localiser weighs there too
  bool localising_ = false;           ///< filter_ is a Localizer on a loaded map
  estimator::Scan scan_{};
  uint64_t dropped_observations_ = 0;
  mutable std::string error_;  // reserved in init(): a failing step does not allocate for it
};

}  // namespace poleslam::capi
