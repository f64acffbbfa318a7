// platform/suite/evaluate.hpp: `poleslam eval`'s engine. Runs every world x seed x noise scale
// of a suite on worker threads, summarises each world and scale over the seeds (median, worst,
// the seed of the worst) and checks the goals (docs/eval.md).
//
// Runs are independent (each owns its simulator and a one-thread filter) and their results are
// stored by index, so the outcome is identical for any thread count. Host tooling.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "suite/run.hpp"
#include "suite/suite_file.hpp"

namespace poleslam::suite {

struct EvalOptions {
  int32_t threads = 1;   ///< worker threads, one run each at a time
  std::string log_dir;   ///< when set: one text log per world and seed is written here
  ConfigHook configure;  ///< applied to every run's filter configuration (may be empty)
  FilterFactory make_filter;  ///< every run's filter backend (empty: the CPU backend)
  /// Called after each finished run (from a worker thread, serialised), for progress output.
  std::function<void(size_t done, size_t total)> progress;
};

struct RunRecord {
  size_t world = 0;  ///< index into Suite::worlds
  uint64_t seed = 0;
  double noise_scale = 1.0;
  RunResult result;
};

/// One score over the seeds of one world and scale (successful runs only).
struct ScoreSummary {
  std::string name;
  bool higher_is_worse = true;
  double median = 0.0;      ///< NaN when more than half the values are NaN (ranked as worst)
  double worst = 0.0;       ///< the maximum (or minimum, when lower is worse); NaN ranks worst
  uint64_t worst_seed = 0;  ///< the first seed (in suite order) with the worst value
};

struct GroupSummary {
  size_t world = 0;
  double noise_scale = 1.0;
  int32_t runs = 0;
  int32_t errors = 0;  ///< runs that failed (not in the statistics)
  std::vector<ScoreSummary> scores;
};

struct GoalResult {
  enum class Outcome : uint8_t { kPass, kFail, kNotChecked };
  size_t world = 0;
  const Goal* goal = nullptr;  ///< points into the Suite
  double noise_scale = 1.0;
  Outcome outcome = Outcome::kNotChecked;
  double value = 0.0;  ///< the statistic that was checked
  double limit = 0.0;  ///< the bound it was checked against
  uint64_t seed = 0;   ///< for a worst statistic: the seed of the worst run
  std::string note;    ///< why not checked / failed without a value
};

struct EvalResult {
  std::vector<SensorNoise> noise;    ///< per world: the true noise
  std::vector<RunRecord> runs;       ///< world-major, then seed, then scale (suite order)
  std::vector<GroupSummary> groups;  ///< world-major, then scale
  std::vector<GoalResult> goals;
  std::vector<std::string> errors;  ///< "label seed S xK: why" for every failed run or world
  bool passed() const;              ///< no error and no failed goal
};

/// Runs the whole suite.
EvalResult evaluate(const Suite& suite, const EvalOptions& options);

/// Median, worst and worst seed of `values` (one per seed, in `seeds` order).
ScoreSummary summarise(const std::string& name, bool higher_is_worse,
                       const std::vector<double>& values, const std::vector<uint64_t>& seeds);

/// Checks every world's goals against the groups (used by evaluate()).
std::vector<GoalResult> check_goals(const Suite& suite, const std::vector<GroupSummary>& groups);

/// The human report: per world and noise scale the median, worst and worst seed of every
/// score, then every goal with PASS / FAIL / NOT CHECKED, then the errors and a summary line.
std::string text_report(const Suite& suite, const EvalResult& result);
/// Every run's scores, the summaries and the goals as one JSON object.
nlohmann::json json_report(const Suite& suite, const EvalResult& result);

}  // namespace poleslam::suite
