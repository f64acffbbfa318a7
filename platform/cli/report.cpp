#include "report.hpp"

#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "estimator/capacity.hpp"
#include "estimator/config_table.hpp"
#include "pipeline/slam_runner.hpp"
#include "settings/filter_settings.hpp"

namespace poleslam::cli {

// Every counter must reach the JSON and the summary: a new member of one of these structs fails
// here until make_report and print_summary name it.
static_assert(sizeof(estimator::FilterStats) == 8 * sizeof(uint64_t),
              "FilterStats changed: report the new counter in make_report/print_summary");
static_assert(sizeof(pipeline::RunnerCounters) == 7 * 8,
              "RunnerCounters changed: report the new counter in make_report/print_summary");
static_assert(sizeof(pipeline::ExtractionCounters) == 10 * sizeof(int64_t),
              "ExtractionCounters changed: report the new counter in make_report/print_summary");
static_assert(sizeof(estimator::SiteMapStats) == 4 * sizeof(uint64_t),
              "SiteMapStats changed: report the new counter in make_report/print_summary");
static_assert(sizeof(estimator::TrackQuality) == 9 * 8,
              "TrackQuality changed: report the new member in make_report/print_summary");
static_assert(sizeof(logio::ReaderStats) == 10 * sizeof(int64_t),
              "ReaderStats changed: report the new counter in make_report/print_summary");

std::vector<eval::EstLandmark> estimated_map(const estimator::Filter& filter) {
  return eval::reported_map(filter);
}

namespace {

nlohmann::json number_or_null(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

template <typename T>
nlohmann::json if_scored(bool scored, T v) {
  return scored ? nlohmann::json(v) : nlohmann::json(nullptr);
}

std::string policy_name(const estimator::FilterConfig& cfg) {
  return settings::value_text(*estimator::find_setting("map_full_policy"), cfg);
}

nlohmann::json counters_json(const pipeline::SlamRunner& runner, const estimator::Filter& filter,
                             const logio::ReaderStats* log) {
  const estimator::FilterStats& f = filter.stats();
  const pipeline::RunnerCounters& c = runner.counters();
  nlohmann::json j;
  j["filter"] = {{"predictions", f.predictions},
                 {"updates", f.updates},
                 {"resamples", f.resamples},
                 {"rejected_inputs", f.rejected_inputs},
                 {"rejected_observations", f.rejected_observations},
                 {"map_full_drops", f.map_full_drops},
                 {"map_full_evictions", f.map_full_evictions},
                 {"site_recalls", f.site_recalls}};
  const estimator::SiteMapStats& ss = filter.site_map().stats();
  j["site_map"] = {{"poles", filter.site_map().count()},
                   {"capacity", filter.site_map().capacity()},
                   {"inserted", ss.inserted},
                   {"takeovers", ss.takeovers},
                   {"removed_missed", ss.removed_missed},
                   {"dropped_full", ss.dropped_full}};
  j["runner"] = {
      {"scans", c.scans},
      {"motion_steps", c.motion_steps},
      {"rejected_inputs", c.rejected_inputs},
      {"overfull_scans", c.overfull_scans},
      {"dropped_observations", c.dropped_observations},
      {"twist_queue_overflows", runner.runtime_stats().twist_queue_overflows},
      {"gyro_inputs", runner.runtime_stats().gyro_inputs},
      {"rejected_gyro", runner.runtime_stats().rejected_gyro},
      {"gyro_fallback_steps", runner.runtime_stats().gyro_fallback_steps},
      {"gyro_gaps", runner.runtime_stats().gyro_gaps},
      {"gyro_bias_estimates", runner.runtime_stats().gyro_bias_estimates},
      {"gyro_bias_radps", runner.gyro_bias_radps()},
      {"first_overfull_s", c.overfull_scans > 0
                               ? nlohmann::json(static_cast<double>(c.first_overfull_us) * 1e-6)
                               : nlohmann::json(nullptr)}};
  const pipeline::ExtractionCounters& x = runner.extraction();
  if (x.scans > 0) {
    j["extraction"] = {{"scans", x.scans},
                       {"clusters", x.clusters},
                       {"accepted", x.accepted},
                       {"rejected_width", x.rejected_width},
                       {"rejected_narrow", x.rejected_narrow},
                       {"rejected_edge", x.rejected_edge},
                       {"rejected_range", x.rejected_range},
                       {"rejected_flush", x.rejected_flush},
                       {"dropped_capacity", x.dropped_capacity},
                       {"invalid_beams", x.invalid_beams}};
  }
  const estimator::TrackQuality& t = runner.track();
  j["track"] = {
      {"explained_ratio", t.judged ? nlohmann::json(t.explained_ratio) : nlohmann::json(nullptr)},
      {"min_explained_ratio",
       t.judged ? nlohmann::json(t.min_explained_ratio) : nlohmann::json(nullptr)},
      {"degraded", t.degraded},
      {"scans_counted", t.scans_counted},
      {"scans_degraded", t.scans_degraded},
      {"episodes", t.episodes},
      {"observations_explained", t.observations_explained},
      {"observations_unexplained", t.observations_unexplained},
      {"first_degraded_s", t.scans_degraded > 0
                               ? nlohmann::json(static_cast<double>(t.first_degraded_us) * 1e-6)
                               : nlohmann::json(nullptr)}};
  if (log != nullptr) {
    j["log"] = {{"lines", log->lines},
                {"records", log->records},
                {"scans", log->scans},
                {"observations", log->observations},
                {"dropped_observations", log->dropped_observations},
                {"overfull_scans", log->overfull_scans},
                {"gyros", log->gyros},
                {"params", log->params},
                {"metas", log->metas},
                {"comments", log->comments}};
  }
  return j;
}

}  // namespace

RunReport make_report(const pipeline::SlamRunner& runner, const estimator::Filter& filter,
                      const std::vector<eval::TrueLandmark>& truth_landmarks,
                      const logio::ReaderStats* log, double match_radius_m) {
  RunReport r;
  const auto pairs = eval::pair_by_time(runner.truths(), runner.estimates());
  r.trajectory = eval::score_trajectory(pairs);
  r.pose_scored = r.trajectory.count > 0;
  if (runner.truths().empty()) {
    r.pose_unscored_why = "the input has no truth poses";
  } else if (!r.pose_scored) {
    r.pose_unscored_why = "no estimate lies within the truth's time span (" +
                          std::to_string(runner.estimates().size()) + " estimates, " +
                          std::to_string(runner.truths().size()) + " truth poses)";
  }
  const auto est = estimated_map(filter);
  // Only poles the sensor had in view from the true path are scored (eval::landmarks_in_view).
  const std::vector<eval::TrueLandmark> in_view = eval::landmarks_in_view(
      truth_landmarks, pairs, filter.config().sensor, &r.landmarks_never_in_view);
  r.map = eval::score_map(in_view, est, nullptr, match_radius_m);
  r.map_aligned = eval::score_map(in_view, est, &r.trajectory.alignment, match_radius_m);
  r.map_scored = !in_view.empty();
  const pipeline::RunnerCounters& c = runner.counters();
  const estimator::FilterStats& fs = filter.stats();
  const estimator::FilterConfig& cfg = filter.config();
  const bool ps = r.pose_scored;
  const bool ms = r.map_scored;
  nlohmann::json j;
  j["pose_scored"] = ps;
  j["map_scored"] = ms;
  j["pose_rmse_m"] = if_scored(ps, number_or_null(r.trajectory.pose_rmse_m));
  j["pose_rmse_aligned_m"] = if_scored(ps, number_or_null(r.trajectory.pose_rmse_aligned_m));
  j["heading_rmse_rad"] = if_scored(ps, number_or_null(r.trajectory.heading_rmse_rad));
  j["max_error_m"] = if_scored(ps, number_or_null(r.trajectory.max_error_m));
  j["final_error_m"] = if_scored(ps, number_or_null(r.trajectory.final_error_m));
  j["scored_poses"] = r.trajectory.count;
  j["map_rmse_m"] = if_scored(ms, number_or_null(r.map.map_rmse_m));
  // Aligned map scores use the trajectory's alignment: they need a pose score too.
  j["map_rmse_aligned_m"] = if_scored(ms && ps, number_or_null(r.map_aligned.map_rmse_m));
  j["landmarks_found"] = if_scored(ms, r.map.landmarks_found);
  j["landmarks_spurious"] = if_scored(ms, r.map.landmarks_spurious);
  j["landmarks_true"] = r.map.landmarks_true + r.landmarks_never_in_view;
  j["landmarks_never_in_view"] = r.landmarks_never_in_view;
  j["match_radius_m"] = match_radius_m;
  j["landmarks_estimated"] = r.map.landmarks_estimated;
  j["steps"] = c.scans;
  j["mean_step_us"] = c.scans > 0 ? nlohmann::json(c.step_us_total / static_cast<double>(c.scans))
                                  : nlohmann::json(nullptr);
  j["particles"] = cfg.particles;
  j["mode"] = pipeline::mode_name(cfg.mode);
  j["seed"] = cfg.seed;
  j["threads"] = cfg.threads;
  j["backend"] = filter.backend_name();
  j["neff_final"] = filter.estimate().neff;
  // The most asked-for counters also flat (as before), all of them under "counters".
  j["rejected_inputs"] = c.rejected_inputs;
  j["rejected_observations"] = fs.rejected_observations;
  j["dropped_observations"] = c.dropped_observations;
  j["resamples"] = fs.resamples;
  j["map_full_drops"] = fs.map_full_drops;
  j["map_full_evictions"] = fs.map_full_evictions;
  j["site_recalls"] = fs.site_recalls;
  j["noise_scale_range"] = filter.estimate().noise_scale_range;
  j["noise_scale_bearing"] = filter.estimate().noise_scale_bearing;
  j["odometry_distance_scale"] = filter.estimate().odometry_distance_scale;
  j["odometry_turn_scale"] = filter.estimate().odometry_turn_scale;
  j["site_map_poles"] = filter.site_map().count();
  j["counters"] = counters_json(runner, filter, log);
  nlohmann::json settings_json;
  for (const estimator::Setting* s = estimator::settings_begin(); s != estimator::settings_end();
       ++s) {
    settings_json[s->name] = settings::value_text(*s, cfg);
  }
  j["settings"] = settings_json;
  r.json = j;

  const estimator::SiteMapStats& sms = filter.site_map().stats();
  if (sms.dropped_full > 0) {
    r.warnings.push_back("the site map is full: " + std::to_string(sms.dropped_full) +
                         " confirmed poles found no entry (site_capacity=" +
                         std::to_string(filter.site_map().capacity()) + ")");
  }
  const estimator::Estimate& last = filter.estimate();
  if (last.noise_scale_range > 1.5f || last.noise_scale_bearing > 1.5f) {
    char t[200];
    std::snprintf(t, sizeof t,
                  "the data say the measurement noise is larger than configured: the filter "
                  "raised sigma_range_m by %.2fx and sigma_bearing_rad by %.2fx",
                  last.noise_scale_range, last.noise_scale_bearing);
    r.warnings.push_back(t);
  }
  if (cfg.odometry.enabled && cfg.odometry.max_rel > 0.0f) {
    // A factor at its bound is a measurement clipped, not a calibration: the true error is at
    // least that large, or the calibration follows an estimate that drifts (it compares the
    // odometry with the filter's own motion).
    const double bound = 0.999 * static_cast<double>(cfg.odometry.max_rel);
    const double dd = std::fabs(static_cast<double>(last.odometry_distance_scale) - 1.0);
    const double dt = std::fabs(static_cast<double>(last.odometry_turn_scale) - 1.0);
    if (dd >= bound || dt >= bound) {
      char t[400];
      std::snprintf(t, sizeof t,
                    "the online odometry calibration ended at its bound "
                    "(odometry_calibration_max_rel=%g): distance scale %.4f, turn scale %.4f; "
                    "either the odometry is off by at least that much (check wheel_radius_m, "
                    "track_width_m) or the calibration followed a drifting estimate "
                    "(odometry_calibration=false to rule it out)",
                    static_cast<double>(cfg.odometry.max_rel), last.odometry_distance_scale,
                    last.odometry_turn_scale);
      r.warnings.push_back(t);
    }
  }
  if (fs.map_full_drops > 0) {
    r.warnings.push_back("the map is full: " + std::to_string(fs.map_full_drops) +
                         " new landmarks were dropped (summed over particles and scans) for lack "
                         "of a free slot (" +
                         std::to_string(estimator::kMaxLandmarks) +
                         " per particle, map_full_policy=" + policy_name(cfg) +
                         "); poles beyond the slots are not mapped");
  }
  if (c.overfull_scans > 0) {
    char t[32];
    std::snprintf(t, sizeof t, "%.6f", static_cast<double>(c.first_overfull_us) * 1e-6);
    r.warnings.push_back(std::to_string(c.overfull_scans) + " scans had more than " +
                         std::to_string(estimator::kMaxObservations) +
                         " observations (first at t=" + t + " s); " +
                         std::to_string(c.dropped_observations) + " observations were dropped");
  }
  const estimator::TrackQuality& tq = runner.track();
  if (tq.episodes > 0) {
    char t[320];
    std::snprintf(t, sizeof t,
                  "the track degraded %llu times (first at t=%.3f s; %llu of %llu judged scans): "
                  "the estimate explained under %.0f %% of the observations near its confirmed "
                  "map (lowest %.0f %%); the pose may have been lost there (counters.track)",
                  static_cast<unsigned long long>(tq.episodes),
                  static_cast<double>(tq.first_degraded_us) * 1e-6,
                  static_cast<unsigned long long>(tq.scans_degraded),
                  static_cast<unsigned long long>(tq.scans_counted),
                  100.0 * static_cast<double>(cfg.track.degraded_below),
                  100.0 * tq.min_explained_ratio);
    r.warnings.push_back(t);
  }
  const uint64_t overflows = runner.runtime_stats().twist_queue_overflows;
  if (overflows > 0) {
    r.warnings.push_back(std::to_string(overflows) +
                         " delayed twists were applied early: more were in flight than the "
                         "runtime's queue holds (twist_delay_s x the input rate > " +
                         std::to_string(runtime::Runtime::kTwistQueue) + ")");
  }
  const runtime::RuntimeStats& rs = runner.runtime_stats();
  if (cfg.geometry.gyro_turn && rs.gyro_fallback_steps > 0) {
    r.warnings.push_back(
        std::to_string(rs.gyro_fallback_steps) + " of " + std::to_string(rs.motion_steps) +
        " motion steps took their turn from the odometry: gyro_turn is on, but no live gyro "
        "covered them (" +
        std::to_string(rs.gyro_inputs) + " gyro inputs, " + std::to_string(rs.gyro_gaps) +
        " gaps longer than gyro_timeout_s)");
  }
  if (rs.rejected_gyro > 0) {
    r.warnings.push_back(std::to_string(rs.rejected_gyro) + " of " +
                         std::to_string(rs.gyro_inputs) +
                         " gyro inputs were rejected (not finite, |rate| > 100 rad/s, or not "
                         "later than the one before)");
  }
  if (!cfg.geometry.gyro_turn && rs.gyro_inputs > 0) {
    r.warnings.push_back(std::to_string(rs.gyro_inputs) +
                         " gyro inputs were not used: the setting gyro_turn is off");
  }
  if (c.rejected_inputs > 0) {
    r.warnings.push_back(std::to_string(c.rejected_inputs) +
                         " inputs were rejected by the filter (see counters.filter)");
  }
  return r;
}

void print_summary(const RunReport& r) {
  const nlohmann::json& j = r.json;
  const nlohmann::json& k = j["counters"];
  if (j["mode"].get<std::string>() == "dead-reckoning") {
    // No particles and no random draws: the odometry integrated alone.
    std::printf("dead reckoning (odometry only, no filter), %lld scans",
                static_cast<long long>(j["steps"].get<int64_t>()));
  } else {
    std::printf("mode %s, %d particles, seed %llu, backend %s, %lld steps",
                j["mode"].get<std::string>().c_str(), j["particles"].get<int>(),
                static_cast<unsigned long long>(j["seed"].get<uint64_t>()),
                j["backend"].get<std::string>().c_str(),
                static_cast<long long>(j["steps"].get<int64_t>()));
  }
  if (j["mean_step_us"].is_number())
    std::printf(", %.1f us/step mean", j["mean_step_us"].get<double>());
  std::printf("\n");
  if (r.pose_scored) {
    std::printf("pose RMSE %.4f m (aligned %.4f m), heading RMSE %.5f rad, max error %.4f m\n",
                r.trajectory.pose_rmse_m, r.trajectory.pose_rmse_aligned_m,
                r.trajectory.heading_rmse_rad, r.trajectory.max_error_m);
  } else {
    std::printf("pose NOT SCORED: %s\n", r.pose_unscored_why.c_str());
  }
  if (r.map_scored) {
    if (std::isfinite(r.map.map_rmse_m)) {
      std::printf("map RMSE %.4f m", r.map.map_rmse_m);
    } else {
      std::printf("map RMSE n/a (no landmark estimated)");
    }
    if (r.pose_scored && std::isfinite(r.map_aligned.map_rmse_m)) {
      std::printf(" (aligned %.4f m)", r.map_aligned.map_rmse_m);
    }
    std::printf(", landmarks found %d of %d, spurious %d", r.map.landmarks_found,
                r.map.landmarks_true, r.map.landmarks_spurious);
    if (r.landmarks_never_in_view > 0) {
      std::printf(" (%d more true landmarks never in the sensor's view: not scored)",
                  r.landmarks_never_in_view);
    }
    std::printf("\n");
  } else if (r.landmarks_never_in_view > 0) {
    std::printf(
        "map NOT SCORED: none of the %d true landmarks was ever in the sensor's view "
        "(%d estimated)\n",
        r.landmarks_never_in_view, r.map.landmarks_estimated);
  } else {
    std::printf("map NOT SCORED: the input has no true landmarks (%d estimated)\n",
                r.map.landmarks_estimated);
  }
  const nlohmann::json& f = k["filter"];
  const nlohmann::json& c = k["runner"];
  std::printf(
      "counters: filter %llu updates, %llu predictions, %llu resamples, %llu rejected inputs, "
      "%llu rejected observations (invalid or outside min/max range), map full: %llu dropped, "
      "%llu evicted, %llu site poles recalled\n",
      f["updates"].get<unsigned long long>(), f["predictions"].get<unsigned long long>(),
      f["resamples"].get<unsigned long long>(), f["rejected_inputs"].get<unsigned long long>(),
      f["rejected_observations"].get<unsigned long long>(),
      f["map_full_drops"].get<unsigned long long>(),
      f["map_full_evictions"].get<unsigned long long>(),
      f["site_recalls"].get<unsigned long long>());
  const nlohmann::json& sm = k["site_map"];
  std::printf(
      "counters: site map %d poles of %d, %llu inserted, %llu taken over, %llu removed (missed), "
      "%llu dropped (full)\n",
      sm["poles"].get<int>(), sm["capacity"].get<int>(), sm["inserted"].get<unsigned long long>(),
      sm["takeovers"].get<unsigned long long>(), sm["removed_missed"].get<unsigned long long>(),
      sm["dropped_full"].get<unsigned long long>());
  std::printf(
      "counters: runner %lld scans, %lld motion steps, %lld rejected inputs, %lld overfull scans, "
      "%lld observations dropped\n",
      c["scans"].get<long long>(), c["motion_steps"].get<long long>(),
      c["rejected_inputs"].get<long long>(), c["overfull_scans"].get<long long>(),
      c["dropped_observations"].get<long long>());
  if (c["gyro_inputs"].get<long long>() > 0) {
    std::printf(
        "counters: gyro %lld inputs, %lld rejected, %lld motion steps on the odometry's turn, "
        "%lld gaps, bias %.6f rad/s from %lld standstills\n",
        c["gyro_inputs"].get<long long>(), c["rejected_gyro"].get<long long>(),
        c["gyro_fallback_steps"].get<long long>(), c["gyro_gaps"].get<long long>(),
        c["gyro_bias_radps"].get<double>(), c["gyro_bias_estimates"].get<long long>());
  }
  if (k.contains("extraction")) {
    const nlohmann::json& x = k["extraction"];
    std::printf(
        "counters: extraction %lld scans, %lld clusters, %lld accepted, rejected %lld too wide, "
        "%lld too narrow, %lld at the field edge, %lld out of range, %lld not standing out, "
        "%lld over capacity, %lld invalid beams\n",
        x["scans"].get<long long>(), x["clusters"].get<long long>(), x["accepted"].get<long long>(),
        x["rejected_width"].get<long long>(), x["rejected_narrow"].get<long long>(),
        x["rejected_edge"].get<long long>(), x["rejected_range"].get<long long>(),
        x["rejected_flush"].get<long long>(), x["dropped_capacity"].get<long long>(),
        x["invalid_beams"].get<long long>());
  }
  const nlohmann::json& t = k["track"];
  if (t["explained_ratio"].is_number()) {
    std::printf(
        "track: %.0f %% of the observations near the confirmed map explained now (lowest %.0f %%), "
        "%llu of %llu judged scans degraded in %llu episodes\n",
        100.0 * t["explained_ratio"].get<double>(), 100.0 * t["min_explained_ratio"].get<double>(),
        t["scans_degraded"].get<unsigned long long>(), t["scans_counted"].get<unsigned long long>(),
        t["episodes"].get<unsigned long long>());
  } else {
    std::printf("track: not judged (no confirmed landmark was ever expected in view)\n");
  }
  if (k.contains("log")) {
    const nlohmann::json& l = k["log"];
    std::printf(
        "counters: log %lld lines, %lld records, %lld scans, %lld observations, %lld dropped in "
        "%lld overfull scans, %lld gyro, %lld params, %lld meta, %lld comments\n",
        l["lines"].get<long long>(), l["records"].get<long long>(), l["scans"].get<long long>(),
        l["observations"].get<long long>(), l["dropped_observations"].get<long long>(),
        l["overfull_scans"].get<long long>(), l["gyros"].get<long long>(),
        l["params"].get<long long>(), l["metas"].get<long long>(), l["comments"].get<long long>());
  }
}

void print_warnings(const RunReport& r, const char* cmd) {
  for (const std::string& w : r.warnings)
    std::fprintf(stderr, "poleslam %s: warning: %s\n", cmd, w.c_str());
  if (!r.pose_scored) {
    std::fprintf(stderr, "poleslam %s: pose not scored: %s (exit code %d)\n", cmd,
                 r.pose_unscored_why.c_str(), kExitUnscored);
  }
}

int exit_code(const RunReport& r) {
  return r.pose_scored ? kExitOk : kExitUnscored;
}

bool write_plot(const std::string& path, const std::string& title,
                const std::vector<eval::PlotSegment>& walls, const pipeline::SlamRunner& runner,
                const estimator::Filter& filter,
                const std::vector<eval::TrueLandmark>& truth_landmarks, std::string* error) {
  eval::PlotData d;
  d.title = title;
  d.walls = walls;
  d.true_landmarks = truth_landmarks;
  for (const auto& p : runner.truths()) d.truth_path.push_back(eval::Point2{p.x_m, p.y_m});
  for (const auto& p : runner.estimates()) d.estimated_path.push_back(eval::Point2{p.x_m, p.y_m});
  d.estimated_map = estimated_map(filter);
  return eval::write_svg(path, d, error);
}

int parse_exit(const CLI::App& app, const CLI::ParseError& e) {
  return app.exit(e) == 0 ? kExitOk : kExitUsage;
}

void add_match_radius_option(CLI::App* app, double* match_radius_m) {
  app->add_option("--match-radius", *match_radius_m,
                  "metres: an estimate this near a true landmark finds it (scoring only; default "
                  "0.3; outdoors at long range a bearing error alone exceeds it)")
      ->check(CLI::Validator(
          [](std::string& text) -> std::string {
            char* end = nullptr;
            const double v = std::strtod(text.c_str(), &end);
            return end != text.c_str() && *end == '\0' && std::isfinite(v) && v > 0.0
                       ? std::string()
                       : "must be a positive number of metres, not '" + text + "'";
          },
          "METRES > 0"));
}

void FilterOptions::add_to(CLI::App* app, const std::string& seed_help) {
  app->add_option("--config", config_file,
                  "filter settings from a YAML file's 'filter:' mapping (docs/config.md)");
  app->add_option("--param", params,
                  "set a filter setting NAME=VALUE (repeatable; wins over --config; names: "
                  "poleslam config)");
  app->add_option("--mode", mode, "thesis | fastslam1 | fastslam2 (setting mode)");
  app->add_option("--particles", particles, "particle count (setting particles)");
  app->add_option("--seed", seed, seed_help);
  app->add_option("--threads", threads, "CPU worker threads (setting threads)");
}

bool FilterOptions::apply(estimator::FilterConfig* cfg, std::string* error) const {
  if (!config_file.empty() && !settings::apply_yaml_file(config_file, cfg, error)) return false;
  if (!settings::apply_param_items(params, cfg, error)) return false;
  const std::pair<const char*, const std::string*> shorthands[] = {
      {"mode", &mode}, {"particles", &particles}, {"seed", &seed}, {"threads", &threads}};
  for (const auto& [name, value] : shorthands) {
    if (!value->empty() &&
        !settings::apply(name, *value, std::string("--") + name + " " + *value, cfg, error)) {
      return false;
    }
  }
  return true;
}

int fail(const char* cmd, const std::string& message, int code) {
  std::fprintf(stderr, "poleslam %s: %s\n", cmd, message.c_str());
  return code;
}

}  // namespace poleslam::cli
