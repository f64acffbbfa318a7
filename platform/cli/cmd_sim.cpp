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
#include "localise.hpp"
#include "logio/log.hpp"
#include "pipeline/sim_setup.hpp"
#include "pipeline/slam_runner.hpp"
#include "report.hpp"
#include "settings/filter_settings.hpp"
#include "sim/simulator.hpp"
#include "trajectory_out.hpp"

namespace poleslam::cli {
namespace {

constexpr const char* kCmd = "sim";

// Settings a world determines (pipeline::filter_config_for_world), written to --write-log. obs
// lines are in the scanner frame: the mount tells replay where the scanner sits.
constexpr const char* kWorldSettings[] = {"wheel_radius_m", "track_width_m", "max_range_m",
                                          "fov_rad",        "mount_x_m",     "mount_y_m",
                                          "mount_yaw_rad"};

int run(int argc, char** argv) {
  CLI::App app{"Drive the simulated robot through a world and score the estimate against truth",
               "poleslam sim"};
  std::string world_file, log_file, plot_file, backend = "cpu";
  std::string trajectory_file, truth_trajectory_file;
  bool json = false;
  double match_radius_m = 0.3;
  FilterOptions opts;
  LocaliseOptions loc;
  app.add_option("--world", world_file, "world YAML (default: the built-in laboratory hall)");
  opts.add_to(&app, "seed of the simulator and the filter (default 1)");
  app.add_option("--backend", backend, "cpu | cuda")->check(CLI::IsMember({"cpu", "cuda"}));
  app.add_option("--write-log", log_file, "write the run as a text log (docs/log_format.md)");
  app.add_option("--plot", plot_file, "write truth, estimate and map as SVG");
  app.add_option("--trajectory", trajectory_file, "write the estimated trajectory (TUM format)");
  app.add_option("--truth-trajectory", truth_trajectory_file,
                 "write the ground-truth trajectory (TUM format)");
  app.add_flag("--json", json, "print one JSON object as the last line of stdout");
  add_match_radius_option(&app, &match_radius_m);
  loc.add_to(&app);
  app.footer(kExitCodesHelp);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return parse_exit(app, e);
  }

  std::string err;
  if (!loc.check(&err)) return fail(kCmd, err, kExitUsage);
  sim::WorldConfig world;
  if (world_file.empty()) {
    world = sim::default_world();
  } else if (!sim::load_world(world_file, &world, &err)) {
    return fail(kCmd, err, kExitUsage);
  }
  if (!sim::validate_world(world, &err)) return fail(kCmd, "world: " + err, kExitUsage);

  // --seed seeds the simulator too; it is parsed as the filter's seed setting is.
  estimator::FilterConfig seed_only;
  if (!opts.seed.empty() && !settings::apply("seed", opts.seed, "--seed", &seed_only, &err)) {
    return fail(kCmd, err, kExitUsage);
  }
  const uint64_t seed = seed_only.seed;
  sim::Simulator simulator(world, seed);
  sim::SimTick tick;
  if (!simulator.next(&tick)) return fail(kCmd, "the world's path produced no motion", 1);

  // Lowest first: defaults, what the world says (robot, scanner, the start at the first truth
  // pose so the map frame is the world frame, the seed), --config, --param and the shorthands.
  const estimator::FilterConfig world_cfg = pipeline::filter_config_for_world(world);
  estimator::FilterConfig cfg = world_cfg;
  cfg.initial_pose =
      estimator::Pose2{static_cast<float>(tick.truth_x_m), static_cast<float>(tick.truth_y_m),
                       static_cast<float>(tick.truth_theta_rad)};
  cfg.seed = seed;
  if (!opts.apply(&cfg, &err)) return fail(kCmd, err, kExitUsage);
  estimator::SettingError bad;
  if (estimator::validate_settings(cfg, &bad) != estimator::Status::kOk) {
    return fail(kCmd, bad.text, kExitUsage);
  }
  const estimator::ReflectorConfig refl = pipeline::reflector_config_for_world(world);
  std::string why;
  std::unique_ptr<estimator::Filter> filter = make_run_filter(loc, backend, cfg, nullptr, &why);
  if (!filter) return fail(kCmd, why, 1);

  std::ofstream log_stream;
  std::unique_ptr<logio::LogWriter> log;
  if (!log_file.empty()) {
    log_stream.open(log_file);
    if (!log_stream) return fail(kCmd, "cannot write " + log_file, 1);
    log = std::make_unique<logio::LogWriter>(&log_stream);
    log->comment("PoleSLAM simulated run: world " + world.name + ", seed " + std::to_string(seed));
    log->meta("world", world.name);
    log->meta("seed", std::to_string(seed));
    // The settings the world implies (not this run's overrides): replay picks them up.
    for (const char* name : kWorldSettings) {
      log->param(name, settings::value_text(*estimator::find_setting(name), world_cfg));
    }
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
    // The gyro's reading holds over the tick, from its start: it goes in before the odometry.
    if (tick.has_gyro) runner.on_gyro(tick.gyro_stamp_us, tick.gyro_radps);
    runner.on_odom(tick.stamp_us, tick.left_increment_rad, tick.right_increment_rad);
    runner.on_truth(tick.stamp_us, tick.truth_x_m, tick.truth_y_m, tick.truth_theta_rad);
    if (log) {
      if (tick.has_gyro) log->gyro(logio::us_to_seconds(tick.gyro_stamp_us), tick.gyro_radps);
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
      runner.on_extracted_scan(scan, rstats);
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

  RunReport report = make_report(runner, *filter, truth_lm, nullptr, match_radius_m);
  report.json["world"] = world.name;
  report.json["ticks"] = ticks;
  report_localisation(*filter, &report);
  print_summary(report);
  print_warnings(report, kCmd);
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
  if (!save_map_if_asked(loc, *filter, &err)) return fail(kCmd, err, 1);
  if (json) std::printf("%s\n", report.json.dump().c_str());
  return exit_code(report);
}

CommandRegistrar reg(kCmd, "run the simulated robot end to end and score it", &run);

}  // namespace
}  // namespace poleslam::cli
