#include <cmath>

#include "estimator/config.hpp"
#include "estimator/config_table.hpp"

namespace poleslam::estimator {

Status validate(const FilterConfig& c, const char** why) {
  const char* dummy = nullptr;
  const char** w = (why != nullptr) ? why : &dummy;
  // Each setting on its own: the table's ranges (config_table.cpp), one place for both.
  if (const Setting* bad = first_invalid_setting(c)) {
    *w = bad->invalid;
    return Status::kInvalidArgument;
  }
  // Rules between settings.
#define PS_CHECK(cond, msg)            \
  do {                                 \
    if (!(cond)) {                     \
      *w = msg;                        \
      return Status::kInvalidArgument; \
    }                                  \
  } while (0)
  PS_CHECK(c.sensor.max_range_m > c.sensor.min_range_m, "max_range_m: must be > min_range_m");
  PS_CHECK(c.fastslam.new_landmark_mahalanobis2 >= c.fastslam.gate_mahalanobis2,
           "new_landmark_mahalanobis2: must be >= gate_mahalanobis2");
#undef PS_CHECK
  *w = nullptr;
  return Status::kOk;
}

}  // namespace poleslam::estimator
