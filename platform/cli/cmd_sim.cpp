// `poleslam sim`: the simulated robot end to end on a chosen backend, scored against truth.
#include <unistd.h>
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>

#include "backend_factory.hpp"
#include "command.hpp"
#include "estimator/reflector_extraction.hpp"
#include "logio/log.hpp"
#include "pipeline/sim_setup.hpp"
#include "pipeline/slam_runner.hpp"
#include "report.hpp"
#include "sim/simulator.hpp"
#include "trajectory_out.hpp"

namespace poleslam::cli {
namespace {

constexpr const char* kCmd = "sim";

int run(int argc, char** argv) {
  CLI::App app{"Drive the simulated robot through a world and score the estimate against truth",
               "poleslam sim"};
  std::string world_file, log_file, plot_file, mode_text = "fastslam1", backend = "cpu";
  std::string trajectory_file, truth_trajectory_file;
  int particles = 1000, threads = 1;
  uint64_t seed = 1;
  bool json = false;
  app.add_option("--world", world_file, "world YAML (default: the built-in laboratory hall)");
  app.add_option("--particles", particles, "particle count")->check(CLI::Range(1, 4194304));
  app.add_option("--mode", mode_text, "thesis | fastslam1")
      ->check(CLI::IsMember({"thesis", "fastslam1"}));
  app.add_option("--seed", seed, "seed of the simulator and the filter");
  app.add_option("--threads", threads, "CPU worker threads")->check(CLI::Range(1, 256));
  app.add_option("--backend", backend, "cpu | cuda")->check(CLI::IsMember({"cpu", "cuda"}));
  app.add_option("--write-log", log_file, "write the run as a text log (docs/log_format.md)");
  app.add_option("--plot", plot_file, "write truth, estimate and map as SVG");
  app.add_option("--trajectory", trajectory_file, "write the estimated trajectory (TUM format)");
  app.add_option("--truth-trajectory", truth_trajectory_file,
                 "write the ground-truth trajectory (TUM format)");
  app.add_flag("--json", json, "print one JSON object as the last line of stdout");
  std::vector<std::string> params;
  app.add_option("--param", params, "override a filter parameter NAME=VALUE (repeatable)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }

  sim::WorldConfig world;
  if (world_file.empty()) {
    world = sim::default_world();
  } else {
    std::string err;
    if (!sim::load_world(world_file, &world, &err)) return fail(kCmd, err, 2);
  }
  std::string err;
  if (!sim::validate_world(world, &err)) return fail(kCmd, "world: " + err, 2);

  estimator::FilterConfig cfg = pipeline::filter_config_for_world(world);
  pipeline::parse_mode(mode_text, &cfg.mode);
  cfg.particles = particles;
  cfg.threads = threads;
  cfg.seed = seed;
  if (!apply_param_overrides(params, &cfg, &err)) return fail(kCmd, err, 2);
  const estimator::ReflectorConfig refl = pipeline::reflector_config_for_world(world);

  sim::Simulator simulator(world, seed);
  sim::SimTick tick;
  if (!simulator.next(&tick)) return fail(kCmd, "the world's path produced no motion", 1);
  // The filter starts at the first truth pose (so the map frame is the world frame).
  cfg.initial_pose =
      estimator::Pose2{static_cast<float>(tick.truth_x_m), static_cast<float>(tick.truth_y_m),
                       static_cast<float>(tick.truth_theta_rad)};
  std::string why;
  std::unique_ptr<estimator::Filter> filter = bench::make_filter(backend, &why);
  if (!filter) return fail(kCmd, why, 1);
  const char* bad = nullptr;
  if (estimator::validate(cfg, &bad) != estimator::Status::kOk) return fail(kCmd, bad, 2);
  if (filter->init(cfg) != estimator::Status::kOk) return fail(kCmd, "filter init failed", 1);

  std::ofstream log_stream;
  std::unique_ptr<logio::LogWriter> log;
  if (!log_file.empty()) {
    log_stream.open(log_file);
    if (!log_stream) return fail(kCmd, "cannot write " + log_file, 1);
    log = std::make_unique<logio::LogWriter>(&log_stream);
    log->comment("PoleSLAM simulated run: world " + world.name + ", seed " + std::to_string(seed));
    log->param("world", world.name);
    log->param("seed", std::to_string(seed));
    log->param("wheel_radius_m", std::to_string(world.robot.wheel_radius_m));
    log->param("track_width_m", std::to_string(world.robot.track_width_m));
    log->param("max_range_m", std::to_string(world.lidar.max_range_m));
    log->param("fov_rad", std::to_string(world.lidar.fov_rad));
    // obs lines are in the scanner frame: the mount tells replay where the scanner sits.
    log->param("mount_x_m", std::to_string(world.lidar.mount_x_m));
    log->param("mount_y_m", std::to_string(world.lidar.mount_y_m));
    log->param("mount_yaw_rad", std::to_string(world.lidar.mount_yaw_rad));
    for (const sim::Pole& p : world.poles) log->landmark(p.id, p.centre.x_m, p.centre.y_m);
  }

  pipeline::SlamRunner runner(filter.get());
  std::vector<eval::TrueLandmark> truth_lm;
  for (const sim::Pole& p : world.poles) truth_lm.push_back({p.id, p.centre.x_m, p.centre.y_m});
  static uint8_t reflective[hal::ScanFrame::kMaxBeams];
  static uint8_t valid[hal::ScanFrame::kMaxBeams];
  estimator::Scan scan;
  estimator::ReflectorStats rstats;
  const double total_m = simulator.path_length_m();
  const bool progress = isatty(STDERR_FILENO) != 0;
  int last_pct = -1;
  runner.on_truth(tick.stamp_us, tick.truth_x_m, tick.truth_y_m, tick.truth_theta_rad);
  if (log)
    log->truth(logio::us_to_seconds(tick.stamp_us), tick.truth_x_m, tick.truth_y_m,
               tick.truth_theta_rad);
  int64_t ticks = 1;
  double driven_m = 0.0;
  while (simulator.next(&tick)) {
    ++ticks;
    driven_m += std::fabs(tick.v_mps) * world.robot.control_period_s;
    const double t_s = logio::us_to_seconds(tick.stamp_us);
    runner.on_odom(tick.stamp_us, tick.left_increment_rad, tick.right_increment_rad);
    runner.on_truth(tick.stamp_us, tick.truth_x_m, tick.truth_y_m, tick.truth_theta_rad);
    if (log) {
      log->odom(t_s, tick.left_increment_rad, tick.right_increment_rad);
      log->truth(t_s, tick.truth_x_m, tick.truth_y_m, tick.truth_theta_rad);
    }
    if (tick.has_scan) {
      const estimator::RawScanView view =
          pipeline::view_of(simulator.scan(), tick.stamp_us, reflective, valid);
      const estimator::Status st = estimator::extract_reflectors(view, refl, &scan, &rstats);
      if (st != estimator::Status::kOk && st != estimator::Status::kCapacity) {
        return fail(kCmd, std::string("reflector extraction failed: ") + estimator::to_string(st),
                    1);
      }
      scan.stamp_us = tick.stamp_us;
      runner.on_scan(scan);
      if (log) log->scan(t_s, scan);
    }
    if (progress && total_m > 0.0) {
      const int pct = static_cast<int>(100.0 * driven_m / total_m);
      if (pct / 10 != last_pct / 10) {
        std::fprintf(stderr, "\rsim: %3d%% (%lld ticks)", pct, static_cast<long long>(ticks));
        last_pct = pct;
      }
    }
  }
  runner.finish();
  if (progress) std::fprintf(stderr, "\n");
  if (log && !log->ok()) return fail(kCmd, "writing " + log_file + " failed", 1);

  RunReport report = make_report(runner, *filter, truth_lm);
  report.json["world"] = world.name;
  report.json["ticks"] = ticks;
  print_summary(report, true);
  if (!write_trajectories(runner, trajectory_file, truth_trajectory_file, 0,
                          "poleslam sim " + world.name + " seed " + std::to_string(seed), &err)) {
    return fail(kCmd, err, 1);
  }
  if (!plot_file.empty()) {
    std::vector<eval::PlotSegment> walls;
    for (const sim::Wall& w : world.walls) {
      walls.push_back(eval::PlotSegment{{w.a.x_m, w.a.y_m}, {w.b.x_m, w.b.y_m}, w.reflective});
    }
    if (!write_plot(plot_file, "poleslam sim: " + world.name, walls, runner, *filter, truth_lm,
                    &err)) {
      return fail(kCmd, err, 1);
    }
  }
  if (json) std::printf("%s\n", report.json.dump().c_str());
  return 0;
}

CommandRegistrar reg(kCmd, "run the simulated robot end to end and score it", &run);

}  // namespace
}  // namespace poleslam::cli
