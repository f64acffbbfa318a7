#include "report.hpp"

#include <cmath>
#include <cstdio>

#include "pipeline/slam_runner.hpp"

namespace poleslam::cli {

std::vector<eval::EstLandmark> estimated_map(const estimator::Filter& filter) {
  std::vector<eval::EstLandmark> out;
  // The site map holds every confirmed pole (the best particle's slots hold only those around
  // it when the site has more poles than slots); without one, the best particle's map.
  const estimator::SiteMap& site = filter.site_map();
  if (site.capacity() > 0) {
    for (int32_t i = 0; i < site.count(); ++i) {
      const estimator::SiteLandmark& l = site.at(i);
      out.push_back(eval::EstLandmark{l.x_m, l.y_m, l.cov_xx, l.cov_xy, l.cov_yy, l.id});
    }
    return out;
  }
  const estimator::Estimate& e = filter.estimate();
  for (int32_t k = 0; k < e.landmark_count; ++k) {
    const estimator::MapLandmark& l = e.map[k];
    out.push_back(eval::EstLandmark{l.x_m, l.y_m, l.cov_xx, l.cov_xy, l.cov_yy, l.id});
  }
  return out;
}

namespace {
nlohmann::json number_or_null(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}
}  // namespace

RunReport make_report(const pipeline::SlamRunner& runner, const estimator::Filter& filter,
                      const std::vector<eval::TrueLandmark>& truth_landmarks) {
  RunReport r;
  const auto pairs = eval::pair_by_time(runner.truths(), runner.estimates());
  r.trajectory = eval::score_trajectory(pairs);
  const auto est = estimated_map(filter);
  r.map = eval::score_map(truth_landmarks, est, nullptr);
  r.map_aligned = eval::score_map(truth_landmarks, est, &r.trajectory.alignment);
  const pipeline::RunnerCounters& c = runner.counters();
  const estimator::FilterConfig& cfg = filter.config();
  nlohmann::json j;
  j["pose_rmse_m"] = number_or_null(r.trajectory.pose_rmse_m);
  j["pose_rmse_aligned_m"] = number_or_null(r.trajectory.pose_rmse_aligned_m);
  j["heading_rmse_rad"] = number_or_null(r.trajectory.heading_rmse_rad);
  j["map_rmse_m"] = number_or_null(r.map.map_rmse_m);
  j["map_rmse_aligned_m"] = number_or_null(r.map_aligned.map_rmse_m);
  j["landmarks_found"] = r.map.landmarks_found;
  j["landmarks_true"] = r.map.landmarks_true;
  j["landmarks_spurious"] = r.map.landmarks_spurious;
  j["landmarks_estimated"] = r.map.landmarks_estimated;
  j["max_error_m"] = number_or_null(r.trajectory.max_error_m);
  j["final_error_m"] = number_or_null(r.trajectory.final_error_m);
  j["scored_poses"] = r.trajectory.count;
  j["steps"] = c.scans;
  j["mean_step_us"] = c.scans > 0 ? c.step_us_total / static_cast<double>(c.scans) : 0.0;
  j["rejected_inputs"] = c.rejected_inputs;
  j["particles"] = cfg.particles;
  j["mode"] = pipeline::mode_name(cfg.mode);
  j["seed"] = cfg.seed;
  j["threads"] = cfg.threads;
  j["backend"] = filter.backend_name();
  j["resamples"] = filter.stats().resamples;
  j["neff_final"] = filter.estimate().neff;
  j["map_full_drops"] = filter.stats().map_full_drops;
  j["map_full_evictions"] = filter.stats().map_full_evictions;
  j["site_recalls"] = filter.stats().site_recalls;
  j["noise_scale_range"] = filter.estimate().noise_scale_range;
  j["noise_scale_bearing"] = filter.estimate().noise_scale_bearing;
  const estimator::SiteMapStats& ss = filter.site_map().stats();
  j["site_map_poles"] = filter.site_map().count();
  j["site_map_inserted"] = ss.inserted;
  j["site_map_takeovers"] = ss.takeovers;
  j["site_map_removed_missed"] = ss.removed_missed;
  j["site_map_dropped_full"] = ss.dropped_full;
  r.json = j;
  return r;
}

void print_summary(const RunReport& r, bool have_truth) {
  const nlohmann::json& j = r.json;
  std::printf("mode %s, %d particles, seed %llu, backend %s, %lld steps, %.1f us/step mean\n",
              j["mode"].get<std::string>().c_str(), j["particles"].get<int>(),
              static_cast<unsigned long long>(j["seed"].get<uint64_t>()),
              j["backend"].get<std::string>().c_str(),
              static_cast<long long>(j["steps"].get<int64_t>()), j["mean_step_us"].get<double>());
  if (!have_truth) {
    std::printf("no ground truth in the input: accuracy not scored\n");
    return;
  }
  std::printf("pose RMSE %.4f m (aligned %.4f m), heading RMSE %.5f rad, max error %.4f m\n",
              r.trajectory.pose_rmse_m, r.trajectory.pose_rmse_aligned_m,
              r.trajectory.heading_rmse_rad, r.trajectory.max_error_m);
  std::printf("map RMSE %.4f m (aligned %.4f m), landmarks found %d of %d, spurious %d\n",
              r.map.map_rmse_m, r.map_aligned.map_rmse_m, r.map.landmarks_found,
              r.map.landmarks_true, r.map.landmarks_spurious);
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

bool apply_param_overrides(const std::vector<std::string>& items, estimator::FilterConfig* cfg,
                           std::string* error) {
  for (const std::string& item : items) {
    const size_t eq = item.find('=');
    if (eq == std::string::npos || eq == 0) {
      *error = "--param '" + item + "': expected NAME=VALUE";
      return false;
    }
    bool known = false;
    if (!pipeline::apply_param(item.substr(0, eq), item.substr(eq + 1), cfg, &known, error)) {
      return false;
    }
    if (!known) {
      *error = "--param '" + item.substr(0, eq) + "': unknown parameter";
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
