// platform/bench/bench_filter.hpp: times a Filter backend on the ring scenario.
#pragma once

#include <cstdint>

#include "estimator/filter.hpp"

namespace poleslam::bench {

struct BenchResult {
  int32_t particles = 0;
  int32_t threads = 0;
  int32_t steps = 0;
  double median_step_us = 0.0;
  double p99_step_us = 0.0;
  double mean_step_us = 0.0;
  /// Median CPU time of the calling thread per step: equals the wall time on an idle machine
  /// with threads = 1, and stays meaningful when other processes compete for the cores.
  double median_cpu_us = 0.0;
  double mean_observations = 0.0;
  double mean_landmarks = 0.0;  ///< landmarks in the best particle's map during timing
  uint64_t resamples = 0;
  /// Per-stage GPU medians [us] (CUDA backend with stages on; has_stages false otherwise):
  /// predict, update, weights over all timed steps; resample over the steps that resampled.
  bool has_stages = false;
  double stage_predict_us = 0.0;
  double stage_update_us = 0.0;
  double stage_weights_us = 0.0;
  double stage_resample_us = 0.0;
  int32_t resampling_steps = 0;  ///< timed steps that resampled
};

/// Runs the warm-up lap, then times `timed_steps` predict+update steps on `filter`, which must
/// be constructed but not initialised; `config.initial_pose` is set from the scenario. `stages`:
/// also collect the CUDA backend's per-stage GPU times (ignored for other backends).
/// @return false with *why if init or a step failed.
bool run_filter_bench(estimator::Filter* filter, estimator::FilterConfig config,
                      int32_t timed_steps, BenchResult* out, const char** why, bool stages = false);

}  // namespace poleslam::bench
