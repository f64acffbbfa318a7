// platform/pipeline/slam_runner.hpp: host-side recording around the shared estimation loop
// (runtime::Runtime), for `poleslam sim`, `poleslam replay` and the evaluation tools: every scan
// step's estimate and the truth are kept for scoring, wall time per scan step is summed.
//
// The loop itself (motion policy, one step per scan, counters) is the runtime's; by default the
// historical policy: wheel increments summed between scans and applied as one motion step right
// before the scan's update. Host code (allocates while recording); single-threaded use.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "estimator/config.hpp"
#include "estimator/filter.hpp"
#include "estimator/reflector_extraction.hpp"
#include "eval/score.hpp"
#include "hal/scan_frame.hpp"
#include "runtime/runtime.hpp"

namespace poleslam::pipeline {

struct RunnerCounters {
  int64_t scans = 0;
  int64_t motion_steps = 0;
  int64_t rejected_inputs = 0;       ///< odometry/twist/scan the filter refused
  int64_t overfull_scans = 0;        ///< scans that came with more than kMaxObservations poles
  int64_t dropped_observations = 0;  ///< the observations those scans lost
  uint64_t first_overfull_us = 0;    ///< stamp of the first overfull scan (0: none)
  double step_us_total = 0.0;        ///< wall time of motion+update for each scan
};

/// Reflector extraction's counters (estimator::ReflectorStats) summed over a run.
struct ExtractionCounters {
  int64_t scans = 0;
  int64_t clusters = 0;
  int64_t accepted = 0;  ///< observations produced (including those dropped for capacity)
  int64_t rejected_width = 0;
  int64_t rejected_narrow = 0;
  int64_t rejected_edge = 0;
  int64_t rejected_range = 0;
  int64_t rejected_flush = 0;  ///< not standing out of its surroundings
  int64_t dropped_capacity = 0;
  int64_t invalid_beams = 0;
  void add(const estimator::ReflectorStats& s);
};

class SlamRunner : private runtime::Sink {
 public:
  /// `filter` must be initialised; it is borrowed for the runner's lifetime.
  explicit SlamRunner(estimator::Filter* filter, const runtime::RuntimeConfig& config = {});

  void on_odom(uint64_t stamp_us, double left_rad, double right_rad);
  void on_twist(uint64_t stamp_us, double v_mps, double omega_radps);
  void on_gyro(uint64_t stamp_us, double omega_radps);
  /// Applies pending motion, then the scan. Records the estimate. `dropped_observations`: poles
  /// the scan lost before it got here because it had more than kMaxObservations (a log
  /// reader's Record::scan_dropped); counted in overfull_scans / dropped_observations.
  void on_scan(const estimator::Scan& scan, int32_t dropped_observations = 0);
  /// A scan that came out of reflector extraction: its counters are summed (extraction()), the
  /// poles it dropped for capacity counted as above, then on_scan.
  void on_extracted_scan(const estimator::Scan& scan, const estimator::ReflectorStats& stats);
  void on_truth(uint64_t stamp_us, double x_m, double y_m, double theta_rad);
  /// Applies motion still pending at the end of the input.
  void finish();
  /// Also records the estimate after motion once `period_us` has passed without a recorded one
  /// (0, the default: only after scans), so that long stretches without scans are scored and
  /// written too: the runtime's odometry-only step (RuntimeConfig::odometry_only_after_us),
  /// driven by the input stamps. Wheel increments are applied at scans under the per-scan
  /// policy, so in practice this adds poses between scans for twist input.
  void set_estimate_period_us(uint64_t period_us);

  const std::vector<eval::TimedPose>& estimates() const { return estimates_; }
  const std::vector<eval::TimedPose>& truths() const { return truths_; }
  const RunnerCounters& counters() const;
  const ExtractionCounters& extraction() const { return extraction_; }
  const runtime::RuntimeStats& runtime_stats() const { return runtime_.stats(); }
  double gyro_bias_radps() const { return runtime_.gyro_bias_radps(); }
  /// The runtime's track monitor (estimator/track_monitor.hpp).
  const estimator::TrackQuality& track() const { return runtime_.track(); }

 private:
  void on_published(const runtime::Published& p) override;

  runtime::Runtime runtime_;
  std::vector<eval::TimedPose> estimates_;
  std::vector<eval::TimedPose> truths_;
  mutable RunnerCounters counters_;
  ExtractionCounters extraction_;
};

/// The runtime's (runtime/runtime.hpp).
using runtime::view_of;

/// Sets one filter setting by its name (docs/config.md, the table in estimator/config_table.hpp).
/// @return true with *known = true if the name is a setting and the value valid; false with
/// *error for a setting with a bad value; true with *known = false for a name that is no
/// setting (the caller must treat that as an error: settings::apply does, with file and line).
bool apply_param(const std::string& name, const std::string& value, estimator::FilterConfig* cfg,
                 bool* known, std::string* error);

/// Parses a word of the `mode` setting ("thesis", "fastslam1"). @return false for anything else.
bool parse_mode(const std::string& text, estimator::Mode* mode);
const char* mode_name(estimator::Mode mode);

}  // namespace poleslam::pipeline
