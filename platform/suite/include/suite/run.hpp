// platform/suite/run.hpp: one run of the suite, a world x seed x noise scale, through the
// product loop (pipeline::SlamRunner, as `poleslam sim` and `replay`), scored against truth;
// the world's true sensor noise; the text log of a run (docs/eval.md, docs/log_format.md).
//
// Host tooling (allocates). Threading: every function is safe to call from several threads at
// once on different arguments (a run owns its simulator and filter).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "estimator/config.hpp"
#include "estimator/filter.hpp"
#include "logio/log.hpp"
#include "sim/simulator.hpp"
#include "suite/world_source.hpp"

namespace poleslam::suite {

/// Sensor noise of extracted observations: what the filter's sensor model should say.
struct SensorNoise {
  double sigma_range_m = 0.0;
  double sigma_bearing_rad = 0.0;
  int64_t samples = 0;  ///< observations measured (0: taken from the world file)
};

/// The seed of the beam simulator's run that measures a world's extraction noise (kept apart
/// from the run seeds so every seed's filter gets the same sensor model).
constexpr uint64_t kNoiseMeasurementSeed = 0;

/// The world's true observation noise. Feature simulator: features.sigma_range_m and
/// sigma_bearing_rad. Beam simulator: measured, the r.m.s. range and bearing error of every
/// extracted pole within 0.3 m of a true pole over one whole run (seed kNoiseMeasurementSeed),
/// against the truth pose. @return false with *error when fewer than 100 poles were extracted.
bool true_noise(SimulatorKind kind, const sim::WorldConfig& world, SensorNoise* out,
                std::string* error);

/// Called after the world's settings and the scaled noise are in the configuration (for
/// `--param` overrides). @return false with *error to fail the run.
using ConfigHook = std::function<bool(estimator::FilterConfig*, std::string*)>;
/// Makes a run's filter (a backend), or nullptr with *why. Called from the worker threads.
using FilterFactory = std::function<std::unique_ptr<estimator::Filter>(std::string* why)>;

struct RunSpec {
  SimulatorKind kind = SimulatorKind::kBeam;
  const sim::WorldConfig* world = nullptr;  ///< borrowed for the call
  uint64_t seed = 1;                        ///< simulator and filter
  double noise_scale = 1.0;                 ///< filter's sigma = true noise * scale
  SensorNoise noise;                        ///< the world's true noise (true_noise())
  estimator::Mode mode = estimator::Mode::kFastSlam1;
  int32_t particles = 1000;
  ConfigHook configure;  ///< may be empty
  FilterFactory make_filter;  ///< empty: the CPU backend (one thread)
  std::string log_path;  ///< when set, the run's inputs are written there as a text log
};

/// One score of a run; a higher value is worse unless `higher_is_worse` is false.
struct Score {
  std::string name;
  double value = 0.0;
  bool higher_is_worse = true;
};

struct RunResult {
  bool ok = false;
  std::string error;  ///< !ok: why (a run that scored no pose is an error)
  std::vector<Score> scores;
  float sigma_range_m = 0.0f;  ///< what the filter was given
  float sigma_bearing_rad = 0.0f;
  double mean_step_us = 0.0;  ///< wall time per scan (not a score: it varies run to run)
};

/// Names of the scores run_world() reports for that simulator, in order (filter scores first,
/// then the source's counters).
std::vector<std::string> score_names(SimulatorKind kind);

/// Runs the spec. The filter (spec.make_filter's, else the CPU backend; one thread) starts at the first truth pose with the
/// world's geometry, scanner mount, range and field (pipeline::filter_config_for_world), the
/// scaled noise and then spec.configure.
RunResult run_world(const RunSpec& spec);

/// The log's settings for a run: `param` lines for world, seed, the robot geometry, the
/// scanner's mount, range and field and the true noise, and the world's poles.
void write_log_header(logio::LogWriter* log, const sim::WorldConfig& world, SimulatorKind kind,
                      uint64_t seed, const SensorNoise& noise);
/// One tick: odom (not for the first tick, whose pose is the start), truth, and its scan.
void write_log_tick(logio::LogWriter* log, const SourceTick& t, bool first);

}  // namespace poleslam::suite
