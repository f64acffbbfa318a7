// platform/cli/report.hpp: scoring, summary, warnings and JSON shared by `sim`, `replay` and the
// other commands that run the filter.
//
// Nothing silent: every counter of estimator::FilterStats, pipeline::RunnerCounters,
// pipeline::ExtractionCounters and logio::ReaderStats is in the JSON ("counters") and in the
// text summary; a score that could not be computed is JSON null and said so, never 0.
#pragma once

#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "estimator/filter.hpp"
#include "eval/score.hpp"
#include "eval/svg_plot.hpp"
#include "logio/log.hpp"
#include "pipeline/slam_runner.hpp"

namespace poleslam::cli {

/// Exit codes of every command (README, `poleslam --help`).
constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;   ///< runtime failure: unreadable input, malformed log, backend
constexpr int kExitUsage = 2;     ///< bad option, setting or configuration file
constexpr int kExitUnscored = 3;  ///< the run completed but no pose could be scored
constexpr const char* kExitCodesHelp =
    "exit codes: 0 ok; 1 runtime failure (unreadable or malformed input, backend error); 2 bad "
    "option, setting or configuration file; 3 the run completed but no pose was scored (no "
    "truth to compare with)";

struct RunReport {
  eval::TrajectoryScore trajectory;
  eval::MapScore map;
  eval::MapScore map_aligned;
  bool pose_scored = false;  ///< at least one estimate paired with truth
  bool map_scored = false;   ///< the input had true landmarks the sensor had in view
  /// True landmarks never inside the sensor's field from the true path: not scored (map RMSE,
  /// found and spurious are over the others).
  int32_t landmarks_never_in_view = 0;
  std::string pose_unscored_why;
  std::vector<std::string> warnings;  ///< printed on stderr by print_warnings
  nlohmann::json json;
};

/// Scores a finished run against truth (poses from the runner, landmarks given) and fills the
/// JSON object with the contract keys (pose_rmse_m, ..., mean_step_us), every counter and
/// context. `log`: the reader's counters when the input was a log (else null).
RunReport make_report(const pipeline::SlamRunner& runner, const estimator::Filter& filter,
                      const std::vector<eval::TrueLandmark>& truth_landmarks,
                      const logio::ReaderStats* log = nullptr, double match_radius_m = 0.3);

/// `--match-radius M`: how near an estimate must be to count a true landmark found (scoring
/// only; default 0.3 m, docs/scoring.md). Registered on `app`, checked > 0.
void add_match_radius_option(CLI::App* app, double* match_radius_m);

/// Human summary on stdout (the JSON line, when asked, comes after it).
void print_summary(const RunReport& r);
/// The report's warnings on stderr, "poleslam CMD: warning: ...".
void print_warnings(const RunReport& r, const char* cmd);
/// kExitOk, or kExitUnscored when no pose was scored.
int exit_code(const RunReport& r);

/// Plot of the run. @return false with *error.
bool write_plot(const std::string& path, const std::string& title,
                const std::vector<eval::PlotSegment>& walls, const pipeline::SlamRunner& runner,
                const estimator::Filter& filter,
                const std::vector<eval::TrueLandmark>& truth_landmarks, std::string* error);

/// Estimated map of the filter's best particle, as eval landmarks.
std::vector<eval::EstLandmark> estimated_map(const estimator::Filter& filter);

/// Filter options every filter-running command shares: --config FILE.yaml, --param NAME=VALUE
/// and the shorthands --mode, --particles, --seed, --threads for the settings of those names.
/// Values stay text until apply(): the settings table parses and range-checks all of them.
struct FilterOptions {
  std::string config_file;
  std::vector<std::string> params;
  std::string mode, particles, seed, threads;  ///< empty: not given
  /// Registers the options on `app` (`seed_help` says what --seed seeds in this command).
  void add_to(CLI::App* app, const std::string& seed_help = "filter seed (setting seed)");
  /// Applies, lowest first: --config, --param, the shorthands. @return false with *error.
  bool apply(estimator::FilterConfig* cfg, std::string* error) const;
};

/// A command-line parse error: CLI11 prints it (or the help), and the exit code is kExitOk for
/// --help, else kExitUsage (CLI11's own codes, 105 and up, are not the documented ones).
int parse_exit(const CLI::App& app, const CLI::ParseError& e);

/// Prints "poleslam <cmd>: message" to stderr and returns the exit code.
int fail(const char* cmd, const std::string& message, int code = kExitFailure);

}  // namespace poleslam::cli
