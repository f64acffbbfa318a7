// platform/cli/report.hpp: scoring, summary and JSON shared by `sim` and `replay`.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "estimator/filter.hpp"
#include "eval/score.hpp"
#include "eval/svg_plot.hpp"
#include "pipeline/slam_runner.hpp"

namespace poleslam::cli {

struct RunReport {
  eval::TrajectoryScore trajectory;
  eval::MapScore map;
  eval::MapScore map_aligned;
  nlohmann::json json;
};

/// Scores a finished run against truth (poses from the runner, landmarks given) and fills the
/// JSON object with the contract keys (pose_rmse_m, ..., mean_step_us) and context.
RunReport make_report(const pipeline::SlamRunner& runner, const estimator::Filter& filter,
                      const std::vector<eval::TrueLandmark>& truth_landmarks);

/// Human summary on stdout (the JSON line, when asked, comes after it).
void print_summary(const RunReport& r, bool have_truth);

/// Plot of the run. @return false with *error.
bool write_plot(const std::string& path, const std::string& title,
                const std::vector<eval::PlotSegment>& walls, const pipeline::SlamRunner& runner,
                const estimator::Filter& filter,
                const std::vector<eval::TrueLandmark>& truth_landmarks, std::string* error);

/// Estimated map of the filter's best particle, as eval landmarks.
std::vector<eval::EstLandmark> estimated_map(const estimator::Filter& filter);

/// Applies `--param NAME=VALUE` overrides (names of pipeline::apply_param). @return false with
/// *error for a malformed item, an unknown name or a bad value.
bool apply_param_overrides(const std::vector<std::string>& items, estimator::FilterConfig* cfg,
                           std::string* error);

/// Prints "poleslam <cmd>: message" to stderr and returns the exit code.
int fail(const char* cmd, const std::string& message, int code = 1);

}  // namespace poleslam::cli
