// platform/cli/localise.hpp: `--localise-map FILE [--global]` and `--save-map FILE` of `sim`
// and `replay` (docs/localisation.md): localisation on a saved map instead of SLAM, and saving
// the map a run ends with.
#pragma once

#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "estimator/config.hpp"
#include "estimator/filter.hpp"
#include "report.hpp"

namespace poleslam::cli {

struct LocaliseOptions {
  std::string map_file;  ///< --localise-map: empty = SLAM
  bool global = false;   ///< --global: unknown start (setting loc_global_start)
  std::string save_map;  ///< --save-map: write the final map here
  void add_to(CLI::App* app);
  bool localising() const { return !map_file.empty(); }
  /// --global without --localise-map: *error.
  bool check(std::string* error) const;
};

/// With --localise-map: loads and checks the map file, builds an estimator::Localizer weighing on
/// `backend` (cpu: the worker pool, cuda: the GPU), inits it with `cfg` (loc_global_start set by
/// --global) and gives it the map. Without: nullptr and no error (the caller builds its SLAM
/// filter). @return the filter or nullptr with *error.
std::unique_ptr<estimator::Filter> make_localizer(const LocaliseOptions& o,
                                                  const std::string& backend,
                                                  estimator::FilterConfig cfg, std::string* error);

/// The run's filter, initialised with `cfg`: the Localizer on the saved map with --localise-map,
/// else `slam` when given (replay's --dead-reckoning), else the SLAM filter of `backend`.
/// @return nullptr with *error (init failures name the backend's reason).
std::unique_ptr<estimator::Filter> make_run_filter(const LocaliseOptions& o,
                                                   const std::string& backend,
                                                   const estimator::FilterConfig& cfg,
                                                   std::unique_ptr<estimator::Filter> slam,
                                                   std::string* error);

/// Adds `localisation` to the report's JSON (converged, time to converge, map poles, matched and
/// outlier observations) and prints a line, when `filter` is a Localizer; else nothing.
void report_localisation(const estimator::Filter& filter, RunReport* report);

/// With --save-map: writes the filter's map (mapio::map_from_filter) atomically. @return false
/// with *error when writing failed.
bool save_map_if_asked(const LocaliseOptions& o, const estimator::Filter& filter,
                       std::string* error);

}  // namespace poleslam::cli
