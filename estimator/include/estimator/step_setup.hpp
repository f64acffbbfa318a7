// estimator/step_setup.hpp: what every backend derives from the configuration and from each scan
// before the per-particle functions run. Owned by neither backend: the CPU and CUDA filters (and
// tests, tools) call the same code, so both see the same parameters and the same scan context.
#pragma once

#include <cstdint>

#include "estimator/config.hpp"
#include "estimator/scan_context.hpp"
#include "estimator/types.hpp"

namespace poleslam::estimator {

/// Flattens the measurement-step parameters of `c` (assumed valid: see validate()).
UpdateParams make_update_params(const FilterConfig& c);

/// Builds the per-scan context from `scan` (observations in the scanner frame). Observations with
/// non-finite values, a range outside [min_range_m, max_range_m] or a bearing outside
/// (-2 pi, 2 pi) are skipped; only the first
/// kMaxObservations are read. @return the number skipped.
int32_t make_scan_context(const Scan& scan, const SensorModel& sensor, uint32_t scan_index,
                          ScanContext* out);

}  // namespace poleslam::estimator
