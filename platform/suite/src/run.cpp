#include "suite/run.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>

#include "estimator/config_table.hpp"
#include "estimator/particle_filter_cpu.hpp"
#include "eval/score.hpp"
#include "pipeline/sim_setup.hpp"
#include "pipeline/slam_runner.hpp"
#include "units/angle.hpp"

namespace poleslam::suite {
namespace {

/// What a finished run's scores are read from.
struct RunFigures {
  const eval::TrajectoryScore& traj;
  const eval::MapScore& map;
  const eval::MapScore& map_aligned;
  const pipeline::SlamRunner& runner;
  const estimator::Filter& filter;
  const WorldSource& source;
};

struct ScoreInfo {
  const char* name;
  bool higher_is_worse;
  double (*value)(const RunFigures&);
};

double count(uint64_t n) {
  return static_cast<double>(n);
}

// The filter's scores, in report order (docs/eval.md defines each).
const ScoreInfo kFilterScores[] = {
    {"pose_rmse_m", true, [](const RunFigures& f) { return f.traj.pose_rmse_m; }},
    {"pose_rmse_aligned_m", true, [](const RunFigures& f) { return f.traj.pose_rmse_aligned_m; }},
    {"heading_rmse_rad", true, [](const RunFigures& f) { return f.traj.heading_rmse_rad; }},
    {"max_error_m", true, [](const RunFigures& f) { return f.traj.max_error_m; }},
    {"final_error_m", true, [](const RunFigures& f) { return f.traj.final_error_m; }},
    {"map_rmse_m", true, [](const RunFigures& f) { return f.map.map_rmse_m; }},
    {"map_rmse_aligned_m", true, [](const RunFigures& f) { return f.map_aligned.map_rmse_m; }},
    {"matched_rmse_m", true, [](const RunFigures& f) { return f.map.matched_rmse_m; }},
    {"landmarks_found", false,
     [](const RunFigures& f) { return static_cast<double>(f.map.landmarks_found); }},
    {"landmarks_missed", true,
     [](const RunFigures& f) {
       return static_cast<double>(f.map.landmarks_true - f.map.landmarks_found);
     }},
    {"landmarks_spurious", true,
     [](const RunFigures& f) { return static_cast<double>(f.map.landmarks_spurious); }},
    {"landmarks_estimated", true,
     [](const RunFigures& f) { return static_cast<double>(f.map.landmarks_estimated); }},
    {"scored_poses", false, [](const RunFigures& f) { return static_cast<double>(f.traj.count); }},
    {"steps", false,
     [](const RunFigures& f) { return static_cast<double>(f.runner.counters().scans); }},
    {"rejected_inputs", true,
     [](const RunFigures& f) { return static_cast<double>(f.runner.counters().rejected_inputs); }},
    {"overfull_scans", true,
     [](const RunFigures& f) { return static_cast<double>(f.runner.counters().overfull_scans); }},
    {"dropped_observations", true,
     [](const RunFigures& f) {
       return static_cast<double>(f.runner.counters().dropped_observations);
     }},
    {"gyro_fallback_steps", true,
     [](const RunFigures& f) {
       return static_cast<double>(f.runner.runtime_stats().gyro_fallback_steps);
     }},
    {"rejected_observations", true,
     [](const RunFigures& f) { return count(f.filter.stats().rejected_observations); }},
    {"map_full_drops", true,
     [](const RunFigures& f) { return count(f.filter.stats().map_full_drops); }},
    {"map_full_evictions", true,
     [](const RunFigures& f) { return count(f.filter.stats().map_full_evictions); }},
    {"resamples", true, [](const RunFigures& f) { return count(f.filter.stats().resamples); }},
    {"neff_final", false, [](const RunFigures& f) { return f.filter.estimate().neff; }},
    {"site_recalls", true,
     [](const RunFigures& f) { return count(f.filter.stats().site_recalls); }},
    {"noise_scale_range", true,
     [](const RunFigures& f) {
       return static_cast<double>(f.filter.estimate().noise_scale_range);
     }},
    {"noise_scale_bearing", true,
     [](const RunFigures& f) {
       return static_cast<double>(f.filter.estimate().noise_scale_bearing);
     }},
    {"site_map_poles", false,
     [](const RunFigures& f) { return static_cast<double>(f.filter.site_map().count()); }},
    {"site_map_inserted", true,
     [](const RunFigures& f) { return count(f.filter.site_map().stats().inserted); }},
    {"site_map_takeovers", true,
     [](const RunFigures& f) { return count(f.filter.site_map().stats().takeovers); }},
    {"site_map_removed_missed", true,
     [](const RunFigures& f) { return count(f.filter.site_map().stats().removed_missed); }},
    {"site_map_dropped_full", true,
     [](const RunFigures& f) { return count(f.filter.site_map().stats().dropped_full); }},
};

double observations(const RunFigures& f) {
  return static_cast<double>(f.source.observations());
}

// What the beam simulator's reflector extraction did (pipeline::ExtractionCounters).
const ScoreInfo kBeamScores[] = {
    {"observations", false, observations},
    {"extraction_clusters", false,
     [](const RunFigures& f) { return static_cast<double>(f.runner.extraction().clusters); }},
    {"extraction_rejected_width", true,
     [](const RunFigures& f) { return static_cast<double>(f.runner.extraction().rejected_width); }},
    {"extraction_rejected_narrow", true,
     [](const RunFigures& f) {
       return static_cast<double>(f.runner.extraction().rejected_narrow);
     }},
    {"extraction_rejected_edge", true,
     [](const RunFigures& f) { return static_cast<double>(f.runner.extraction().rejected_edge); }},
    {"extraction_rejected_range", true,
     [](const RunFigures& f) { return static_cast<double>(f.runner.extraction().rejected_range); }},
    {"extraction_rejected_flush", true,
     [](const RunFigures& f) { return static_cast<double>(f.runner.extraction().rejected_flush); }},
    {"extraction_invalid_beams", true,
     [](const RunFigures& f) { return static_cast<double>(f.runner.extraction().invalid_beams); }},
};

// What the feature simulator did (sim::FeatureStats).
const ScoreInfo kFeatureScores[] = {
    {"observations", false, observations},
    {"poles_in_view", false,
     [](const RunFigures& f) {
       return static_cast<double>(f.source.feature_stats().poles_in_view);
     }},
    {"occluded", true,
     [](const RunFigures& f) { return static_cast<double>(f.source.feature_stats().occluded); }},
    {"missed", true,
     [](const RunFigures& f) { return static_cast<double>(f.source.feature_stats().missed); }},
    {"clutter", true,
     [](const RunFigures& f) { return static_cast<double>(f.source.feature_stats().clutter); }},
};

template <typename F>
void each_score(SimulatorKind kind, F&& f) {
  for (const ScoreInfo& s : kFilterScores) f(s);
  if (kind == SimulatorKind::kBeam) {
    for (const ScoreInfo& s : kBeamScores) f(s);
  } else {
    for (const ScoreInfo& s : kFeatureScores) f(s);
  }
}

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.9g", v);
  return buf;
}

RunResult failed(const std::string& why) {
  RunResult r;
  r.error = why;
  return r;
}

}  // namespace

std::vector<std::string> score_names(SimulatorKind kind) {
  std::vector<std::string> names;
  each_score(kind, [&](const ScoreInfo& s) { names.push_back(s.name); });
  return names;
}

bool true_noise(SimulatorKind kind, const sim::WorldConfig& world, SensorNoise* out,
                std::string* error) {
  if (kind == SimulatorKind::kFeatures) {
    *out = SensorNoise{world.features.sigma_range_m, world.features.sigma_bearing_rad, 0};
    return true;
  }
  WorldSource src(kind, world, kNoiseMeasurementSeed);
  const sim::LidarConfig& m = world.lidar;
  SourceTick t;
  double sum_r2 = 0.0, sum_b2 = 0.0;
  int64_t n = 0;
  while (src.next(&t)) {
    if (!t.tick.has_scan) continue;
    const double c = std::cos(t.tick.truth_theta_rad), s = std::sin(t.tick.truth_theta_rad);
    for (int32_t i = 0; i < t.scan.count; ++i) {
      const estimator::Observation& o = t.scan.obs[i];
      const double ox = o.range_m * std::cos(o.bearing_rad);
      const double oy = o.range_m * std::sin(o.bearing_rad);
      double best = 0.3, best_range = 0.0, best_bearing = 0.0;
      for (const sim::Pole& p : world.poles) {
        // The pole in the robot frame, then in the scanner frame.
        const double dx = p.centre.x_m - t.tick.truth_x_m, dy = p.centre.y_m - t.tick.truth_y_m;
        const double rx = c * dx + s * dy - m.mount_x_m, ry = -s * dx + c * dy - m.mount_y_m;
        const double px = std::cos(m.mount_yaw_rad) * rx + std::sin(m.mount_yaw_rad) * ry;
        const double py = -std::sin(m.mount_yaw_rad) * rx + std::cos(m.mount_yaw_rad) * ry;
        const double e = std::hypot(ox - px, oy - py);
        if (e < best) {
          best = e;
          best_range = std::hypot(px, py);
          best_bearing = std::atan2(py, px);
        }
      }
      if (best >= 0.3) continue;
      const double er = o.range_m - best_range;
      const double eb = units::wrap_angle(o.bearing_rad - best_bearing);
      sum_r2 += er * er;
      sum_b2 += eb * eb;
      ++n;
    }
  }
  if (n < 100) {
    *error = "world " + world.name + ": only " + std::to_string(n) +
             " poles extracted along the path, too few to measure the sensor noise";
    return false;
  }
  *out = SensorNoise{std::sqrt(sum_r2 / static_cast<double>(n)),
                     std::sqrt(sum_b2 / static_cast<double>(n)), n};
  return true;
}

void write_log_header(logio::LogWriter* log, const sim::WorldConfig& world, SimulatorKind kind,
                      uint64_t seed, const SensorNoise& noise) {
  log->comment("PoleSLAM suite world " + world.name + " on the " + simulator_name(kind) +
               " simulator, seed " + std::to_string(seed) +
               "; obs in the scanner frame, mounted at mount_x_m/mount_y_m/mount_yaw_rad");
  log->meta("world", world.name);
  log->meta("simulator", simulator_name(kind));
  log->meta("seed", std::to_string(seed));
  log->param("wheel_radius_m", number(world.robot.wheel_radius_m));
  log->param("track_width_m", number(world.robot.track_width_m));
  log->param("max_range_m", number(world.lidar.max_range_m));
  log->param("fov_rad", number(world.lidar.fov_rad));
  log->param("mount_x_m", number(world.lidar.mount_x_m));
  log->param("mount_y_m", number(world.lidar.mount_y_m));
  log->param("mount_yaw_rad", number(world.lidar.mount_yaw_rad));
  log->param("sigma_range_m", number(noise.sigma_range_m));
  log->param("sigma_bearing_rad", number(noise.sigma_bearing_rad));
  for (const sim::Pole& p : world.poles) log->landmark(p.id, p.centre.x_m, p.centre.y_m);
}

void write_log_tick(logio::LogWriter* log, const SourceTick& t, bool first) {
  const double t_s = logio::us_to_seconds(t.tick.stamp_us);
  if (!first && t.tick.has_gyro) {
    log->gyro(logio::us_to_seconds(t.tick.gyro_stamp_us), t.tick.gyro_radps);
  }
  if (!first) log->odom(t_s, t.tick.left_increment_rad, t.tick.right_increment_rad);
  log->truth(t_s, t.tick.truth_x_m, t.tick.truth_y_m, t.tick.truth_theta_rad);
  if (t.tick.has_scan) log->scan(t_s, t.scan);
}

RunResult run_world(const RunSpec& spec) {
  if (spec.world == nullptr) return failed("no world");
  const sim::WorldConfig& world = *spec.world;
  WorldSource src(spec.kind, world, spec.seed);
  SourceTick t;
  if (!src.next(&t)) return failed("the world's path produced no motion");

  estimator::FilterConfig cfg = pipeline::filter_config_for_world(world);
  cfg.mode = spec.mode;
  cfg.particles = spec.particles;
  cfg.seed = spec.seed;
  cfg.threads = 1;
  // The filter starts at the first truth pose, so the map frame is the world frame.
  cfg.initial_pose =
      estimator::Pose2{static_cast<float>(t.tick.truth_x_m), static_cast<float>(t.tick.truth_y_m),
                       static_cast<float>(t.tick.truth_theta_rad)};
  cfg.sensor.sigma_range_m = static_cast<float>(spec.noise.sigma_range_m * spec.noise_scale);
  cfg.sensor.sigma_bearing_rad =
      static_cast<float>(spec.noise.sigma_bearing_rad * spec.noise_scale);
  std::string err;
  if (spec.configure && !spec.configure(&cfg, &err)) return failed(err);
  estimator::SettingError bad;
  if (estimator::validate_settings(cfg, &bad) != estimator::Status::kOk) {
    return failed(std::string("filter settings: ") + bad.text);
  }
  std::unique_ptr<estimator::Filter> made;
  if (spec.make_filter) {
    std::string why;
    made = spec.make_filter(&why);
    if (!made) return failed("filter backend: " + why);
  } else {
    made = std::make_unique<estimator::ParticleFilterCpu>();
  }
  estimator::Filter& filter = *made;
  if (filter.init(cfg) != estimator::Status::kOk) {
    return failed(std::string("filter init failed (") + filter.backend_name() + " backend)");
  }

  std::ofstream log_stream;
  std::unique_ptr<logio::LogWriter> log;
  if (!spec.log_path.empty()) {
    log_stream.open(spec.log_path);
    if (!log_stream) return failed("cannot write " + spec.log_path);
    log = std::make_unique<logio::LogWriter>(&log_stream);
    write_log_header(log.get(), world, spec.kind, spec.seed, spec.noise);
    write_log_tick(log.get(), t, true);
  }

  pipeline::SlamRunner runner(&filter);
  runner.on_truth(t.tick.stamp_us, t.tick.truth_x_m, t.tick.truth_y_m, t.tick.truth_theta_rad);
  while (src.next(&t)) {
    // The gyro's reading holds over the tick, from its start: it goes in before the odometry.
    if (t.tick.has_gyro) runner.on_gyro(t.tick.gyro_stamp_us, t.tick.gyro_radps);
    runner.on_odom(t.tick.stamp_us, t.tick.left_increment_rad, t.tick.right_increment_rad);
    runner.on_truth(t.tick.stamp_us, t.tick.truth_x_m, t.tick.truth_y_m, t.tick.truth_theta_rad);
    if (log) write_log_tick(log.get(), t, false);
    if (t.extracted) {
      runner.on_extracted_scan(t.scan, t.extraction);
    } else if (t.tick.has_scan) {
      runner.on_scan(t.scan, t.dropped);
    }
  }
  runner.finish();
  if (log) {
    log_stream.flush();
    if (!log->ok() || !log_stream) return failed("writing " + spec.log_path + " failed");
  }

  const std::vector<eval::PosePair> pairs = eval::pair_by_time(runner.truths(), runner.estimates());
  const eval::TrajectoryScore traj = eval::score_trajectory(pairs);
  const pipeline::RunnerCounters& rc = runner.counters();
  if (traj.count == 0) {
    return failed("no pose was scored (" + std::to_string(rc.scans) + " scans, " +
                  std::to_string(runner.truths().size()) + " truth poses)");
  }
  std::vector<eval::TrueLandmark> truth_map;
  for (const sim::Pole& p : world.poles) truth_map.push_back({p.id, p.centre.x_m, p.centre.y_m});
  // As sim and replay score: only poles the sensor had in view from the true path.
  truth_map = eval::landmarks_in_view(truth_map, pairs, filter.config().sensor, nullptr);
  const std::vector<eval::EstLandmark> est = eval::reported_map(filter);
  const eval::MapScore map = eval::score_map(truth_map, est, nullptr);
  const eval::MapScore map_aligned = eval::score_map(truth_map, est, &traj.alignment);
  const RunFigures figures{traj, map, map_aligned, runner, filter, src};
  RunResult r;
  r.ok = true;
  each_score(spec.kind, [&](const ScoreInfo& info) {
    r.scores.push_back(Score{info.name, info.value(figures), info.higher_is_worse});
  });
  r.sigma_range_m = cfg.sensor.sigma_range_m;
  r.sigma_bearing_rad = cfg.sensor.sigma_bearing_rad;
  r.mean_step_us = rc.scans > 0 ? rc.step_us_total / static_cast<double>(rc.scans) : 0.0;
  return r;
}

}  // namespace poleslam::suite
