// `poleslam replay LOG`: runs the filter over a recorded or simulated text log
// (docs/log_format.md), or over a UTIAS MRCLAM data set (`--format mrclam DIR --robot N`,
// docs/mrclam.md), and scores it when the input carries truth.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "backend_factory.hpp"
#include "command.hpp"
#include "eval/dead_reckoning.hpp"
#include "localise.hpp"
#include "logio/log.hpp"
#include "mrclam/dataset.hpp"
#include "mrclam/start_pose.hpp"
#include "pipeline/slam_runner.hpp"
#include "report.hpp"
#include "settings/filter_settings.hpp"
#include "trajectory_out.hpp"

namespace poleslam::cli {
namespace {

constexpr const char* kCmd = "replay";

nlohmann::json mrclam_json(const mrclam::DatasetReader& reader, const mrclam::DatasetStats& s) {
  nlohmann::json j;
  j["groundtruth"] = reader.groundtruth_path();
  j["time_origin_s"] = logio::us_to_seconds(reader.time_origin_us());
  j["odometry_rows"] = s.odometry_rows;
  j["odometry_duplicate_stamps"] = s.odometry_duplicate_stamps;
  j["odometry_out_of_order"] = s.odometry_out_of_order;
  j["odometry_before_start"] = s.odometry_before_start;
  j["odometry_gaps_filled"] = s.odometry_gaps_filled;
  j["odometry_fill_records"] = s.odometry_fill_records;
  j["odometry_long_gaps"] = s.odometry_long_gaps;
  j["odometry_longest_gap_s"] = s.odometry_longest_gap_s;
  j["twist_records"] = s.twist_records;
  j["measurement_rows"] = s.measurement_rows;
  j["landmark_detections"] = s.landmark_detections;
  j["clutter_detections"] = s.clutter_detections;
  j["robot_detections_dropped"] = s.robot_detections_dropped;
  j["measurements_before_start"] = s.measurements_before_start;
  j["measurements_out_of_order"] = s.measurements_out_of_order;
  j["measurements_invalid"] = s.measurements_invalid;
  j["scan_overflow_dropped"] = s.scan_overflow_dropped;
  j["frames_without_landmarks"] = s.frames_without_landmarks;
  j["scans"] = s.scans;
  j["observations"] = s.observations;
  j["largest_scan"] = s.largest_scan;
  j["longest_scan_gap_s"] = s.longest_scan_gap_s;
  j["truth_rows"] = s.truth_rows;
  j["truth_before_start"] = s.truth_before_start;
  j["truth_out_of_order"] = s.truth_out_of_order;
  j["truth_records"] = s.truth_records;
  nlohmann::json clutter = nlohmann::json::object();
  for (const auto& kv : s.clutter_by_barcode) clutter[std::to_string(kv.first)] = kv.second;
  j["clutter_by_barcode"] = clutter;
  nlohmann::json robots = nlohmann::json::object();
  for (const auto& kv : s.robot_dropped_by_subject) robots[std::to_string(kv.first)] = kv.second;
  j["robot_dropped_by_subject"] = robots;
  return j;
}

void print_mrclam_summary(const mrclam::DatasetStats& s) {
  std::printf(
      "mrclam: %lld odometry rows -> %lld twist inputs (%lld duplicate stamps superseded, %lld "
      "out of order, %lld before the start dropped; %lld gaps > hold filled with %lld inputs, "
      "%lld outages not filled, longest gap %.3f s)\n",
      static_cast<long long>(s.odometry_rows), static_cast<long long>(s.twist_records),
      static_cast<long long>(s.odometry_duplicate_stamps),
      static_cast<long long>(s.odometry_out_of_order),
      static_cast<long long>(s.odometry_before_start),
      static_cast<long long>(s.odometry_gaps_filled),
      static_cast<long long>(s.odometry_fill_records), static_cast<long long>(s.odometry_long_gaps),
      s.odometry_longest_gap_s);
  std::printf(
      "mrclam: %lld detections -> %lld scans, %lld observations (%lld landmark, %lld clutter "
      "kept); dropped: %lld of robots, %lld before the start, %lld out of order, %lld invalid, "
      "%lld over a scan's capacity; longest time without a scan %.1f s\n",
      static_cast<long long>(s.measurement_rows), static_cast<long long>(s.scans),
      static_cast<long long>(s.observations), static_cast<long long>(s.landmark_detections),
      static_cast<long long>(s.clutter_detections),
      static_cast<long long>(s.robot_detections_dropped),
      static_cast<long long>(s.measurements_before_start),
      static_cast<long long>(s.measurements_out_of_order),
      static_cast<long long>(s.measurements_invalid),
      static_cast<long long>(s.scan_overflow_dropped), s.longest_scan_gap_s);
}

int run(int argc, char** argv) {
  CLI::App app{"Replay a text log or a MRCLAM data set through the filter", "poleslam replay"};
  std::string input, plot_file, backend = "cpu", format = "text";
  std::string trajectory_file, truth_trajectory_file, groundtruth_file, write_log_file;
  int robot = 1;
  bool json = false, known_ids = false, dead_reckoning = false;
  double estimate_period_s = 0.0, start_window_s = 20.0, match_radius_m = 0.3;
  FilterOptions opts;
  LocaliseOptions loc;
  app.add_option("LOG", input, "log file (--format text) or MRCLAM_DatasetN folder (mrclam)")
      ->required();
  app.add_option("--format", format, "text | mrclam")->check(CLI::IsMember({"text", "mrclam"}));
  app.add_option("--robot", robot, "mrclam: robot number")->check(CLI::Range(1, 99));
  app.add_flag("--known-ids", known_ids,
               "mrclam: pass the landmarks' identities to the filter (default: unknown "
               "association)");
  app.add_option("--groundtruth", groundtruth_file,
                 "mrclam: ground-truth file (MRCLAM format; 'none' for none; default: found "
                 "in the folder)");
  app.add_option("--start-window", start_window_s,
                 "mrclam without ground truth: seconds of first sightings that fix the start "
                 "pose in the landmark frame")
      ->check(CLI::Range(1.0, 600.0));
  opts.add_to(&app);
  app.add_flag("--dead-reckoning", dead_reckoning,
               "integrate the motion inputs without a filter (the baseline)");
  app.add_option("--backend", backend, "cpu | cuda")->check(CLI::IsMember({"cpu", "cuda"}));
  app.add_option("--estimate-period", estimate_period_s,
                 "also record the estimate after motion every SECONDS (0: after scans only)")
      ->check(CLI::Range(0.0, 3600.0));
  app.add_option("--plot", plot_file, "write truth, estimate and map as SVG");
  app.add_option("--trajectory", trajectory_file, "write the estimated trajectory (TUM format)");
  app.add_option("--truth-trajectory", truth_trajectory_file,
                 "write the ground-truth trajectory (TUM format)");
  app.add_option("--write-log", write_log_file,
                 "also write the input as a text log (docs/log_format.md): converts a data set");
  app.add_flag("--json", json, "print one JSON object as the last line of stdout");
  add_match_radius_option(&app, &match_radius_m);
  loc.add_to(&app);
  app.footer(kExitCodesHelp);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return parse_exit(app, e);
  }
  const bool is_mrclam = format == "mrclam";
  {
    std::string why;
    if (!loc.check(&why)) return fail(kCmd, why, kExitUsage);
    if (dead_reckoning && loc.localising()) {
      return fail(kCmd, "--dead-reckoning and --localise-map exclude each other", kExitUsage);
    }
  }
  if (!is_mrclam && (known_ids || !groundtruth_file.empty() || app.count("--robot") > 0)) {
    return fail(kCmd, "--robot, --known-ids and --groundtruth need --format mrclam", kExitUsage);
  }

  // A text log is read and validated whole before any filtering (a malformed line, a misspelled
  // param included, fails first); a data set is streamed, its records read ahead only until the
  // start pose is known.
  std::string err;
  logio::LogReader log_reader;
  mrclam::DatasetReader dataset;
  mrclam::DatasetOptions dataset_options;
  std::vector<logio::Record> head;
  auto read_next = [&](logio::Record* r) {
    return is_mrclam ? dataset.next(r, &err) : log_reader.next(r, &err);
  };
  if (is_mrclam) {
    dataset_options.dir = input;
    dataset_options.robot = robot;
    dataset_options.known_ids = known_ids;
    dataset_options.groundtruth_file = groundtruth_file;
    if (!dataset.open(dataset_options, &err)) return fail(kCmd, err, 1);
  } else if (!log_reader.open(input, &err)) {
    return fail(kCmd, err, 1);
  }
  bool stream_done = false;
  for (;;) {
    logio::Record r;
    const logio::ReadStatus st = read_next(&r);
    if (st == logio::ReadStatus::kError) return fail(kCmd, err, 1);
    if (st == logio::ReadStatus::kEnd) {
      stream_done = true;
      break;
    }
    const bool starts = r.type == logio::RecordType::kTruth || r.type == logio::RecordType::kScan;
    head.push_back(std::move(r));
    if (is_mrclam && starts) break;
  }

  // Lowest first: defaults, the start at the first truth pose, the log's param lines (a data
  // set: the adapter's settings), --config, --param and the shorthands.
  estimator::FilterConfig cfg;
  std::vector<eval::TrueLandmark> truth_lm;
  bool have_truth = false;
  for (const logio::Record& r : head) {
    if (r.type == logio::RecordType::kTruth) {
      have_truth = true;
      cfg.initial_pose =
          estimator::Pose2{static_cast<float>(r.truth.x_m), static_cast<float>(r.truth.y_m),
                           static_cast<float>(r.truth.theta_rad)};
      break;
    }
  }
  for (const logio::Record& r : head) {
    if (r.type == logio::RecordType::kParam) {
      const std::string where =
          is_mrclam ? "mrclam_dataset1.yaml" : input + ":" + std::to_string(r.line);
      if (!settings::apply(r.param.name, r.param.value, where, &cfg, &err)) {
        return fail(kCmd, err, 1);
      }
    } else if (r.type == logio::RecordType::kLandmark) {
      truth_lm.push_back(eval::TrueLandmark{r.landmark.id, r.landmark.x_m, r.landmark.y_m});
    }
  }
  nlohmann::json start_json;
  if (is_mrclam && !have_truth) {
    // No pose truth: the map frame is fixed from the first sightings (mrclam/start_pose.hpp).
    mrclam::StartPoseFit fit;
    if (!mrclam::fit_start_pose(dataset_options, start_window_s, &fit, &err)) {
      return fail(kCmd, err, 1);
    }
    cfg.initial_pose = fit.pose;
    std::printf(
        "mrclam: no ground truth; start pose (%.3f m, %.3f m, %.4f rad) fitted to %d detections "
        "of %d landmarks in the first %.0f s (rms %.3f m, %d left out)\n",
        fit.pose.x_m, fit.pose.y_m, fit.pose.theta_rad, fit.detections, fit.landmarks, fit.window_s,
        fit.rms_residual_m, fit.rejected);
    start_json = {{"x_m", fit.pose.x_m},
                  {"y_m", fit.pose.y_m},
                  {"theta_rad", fit.pose.theta_rad},
                  {"detections", fit.detections},
                  {"landmarks", fit.landmarks},
                  {"window_s", fit.window_s},
                  {"rms_residual_m", fit.rms_residual_m}};
  }
  if (!opts.apply(&cfg, &err)) return fail(kCmd, err, kExitUsage);
  estimator::SettingError bad;
  if (estimator::validate_settings(cfg, &bad) != estimator::Status::kOk) {
    return fail(kCmd, bad.text, kExitUsage);
  }
  std::string why;
  std::unique_ptr<estimator::Filter> filter = make_run_filter(
      loc, backend, cfg, dead_reckoning ? std::make_unique<eval::DeadReckoning>() : nullptr, &why);
  if (!filter) return fail(kCmd, why, 1);
  std::ofstream log_stream;
  std::unique_ptr<logio::LogWriter> log;
  if (!write_log_file.empty()) {
    log_stream.open(write_log_file);
    if (!log_stream) return fail(kCmd, "cannot write " + write_log_file, 1);
    log = std::make_unique<logio::LogWriter>(&log_stream);
    log->comment("poleslam replay --format " + format + " " + input +
                 (is_mrclam ? " --robot " + std::to_string(robot) : std::string()));
    if (is_mrclam) {
      log->meta("source", "UTIAS MRCLAM " + input + " robot " + std::to_string(robot));
      log->meta("time_origin_s", std::to_string(logio::us_to_seconds(dataset.time_origin_us())));
    }
  }
  auto write_record = [&](const logio::Record& r) {
    if (!log) return;
    switch (r.type) {
      case logio::RecordType::kOdom:
        log->odom(r.odom.t_s, r.odom.left_rad, r.odom.right_rad);
        break;
      case logio::RecordType::kTwist:
        log->twist(r.twist.t_s, r.twist.v_mps, r.twist.omega_radps);
        break;
      case logio::RecordType::kGyro:
        log->gyro(r.gyro.t_s, r.gyro.omega_radps);
        break;
      case logio::RecordType::kScan:
        log->scan(r.scan_t_s, r.scan);
        break;
      case logio::RecordType::kTruth:
        log->truth(r.truth.t_s, r.truth.x_m, r.truth.y_m, r.truth.theta_rad);
        break;
      case logio::RecordType::kLandmark:
        log->landmark(r.landmark.id, r.landmark.x_m, r.landmark.y_m);
        break;
      case logio::RecordType::kParam:
        log->param(r.param.name, r.param.value);
        break;
      case logio::RecordType::kMeta:
        log->meta(r.meta.key, r.meta.value);
        break;
    }
  };

  pipeline::SlamRunner runner(filter.get());
  runner.set_estimate_period_us(logio::seconds_to_us(estimate_period_s));
  auto feed = [&](const logio::Record& r) {
    switch (r.type) {
      case logio::RecordType::kOdom:
        runner.on_odom(logio::seconds_to_us(r.odom.t_s), r.odom.left_rad, r.odom.right_rad);
        break;
      case logio::RecordType::kTwist:
        runner.on_twist(logio::seconds_to_us(r.twist.t_s), r.twist.v_mps, r.twist.omega_radps);
        break;
      case logio::RecordType::kGyro:
        runner.on_gyro(logio::seconds_to_us(r.gyro.t_s), r.gyro.omega_radps);
        break;
      case logio::RecordType::kScan:
        runner.on_scan(r.scan, r.scan_dropped);
        break;
      case logio::RecordType::kTruth:
        runner.on_truth(logio::seconds_to_us(r.truth.t_s), r.truth.x_m, r.truth.y_m,
                        r.truth.theta_rad);
        break;
      case logio::RecordType::kLandmark:
      case logio::RecordType::kParam:
      case logio::RecordType::kMeta:
        break;
    }
  };
  const size_t n = head.size();
  size_t next_report = n / 10;
  for (size_t i = 0; i < n; ++i) {
    feed(head[i]);
    write_record(head[i]);
    if (n > 100000 && i >= next_report) {
      std::fprintf(stderr, "replay: %zu%%\n", 100 * i / n);
      next_report += n / 10;
    }
  }
  head.clear();
  while (!stream_done) {
    logio::Record r;
    const logio::ReadStatus st = read_next(&r);
    if (st == logio::ReadStatus::kError) return fail(kCmd, err, 1);
    if (st == logio::ReadStatus::kEnd) break;
    if (r.type == logio::RecordType::kParam || r.type == logio::RecordType::kLandmark) {
      return fail(kCmd, "internal: settings or landmarks after the start of the data", 1);
    }
    feed(r);
    write_record(r);
  }
  runner.finish();
  if (log && !log->ok()) return fail(kCmd, "writing " + write_log_file + " failed", 1);
  RunReport report = make_report(runner, *filter, truth_lm,
                                 is_mrclam ? nullptr : &log_reader.stats(), match_radius_m);
  report.json["log"] = input;
  report.json["format"] = format;
  if (dead_reckoning) report.json["mode"] = "dead-reckoning";
  if (is_mrclam) {
    report.json["mrclam"] = mrclam_json(dataset, dataset.stats());
    report.json["mrclam"]["robot"] = robot;
    report.json["mrclam"]["known_ids"] = known_ids;
    if (!start_json.is_null()) report.json["mrclam"]["start_pose_fit"] = start_json;
    print_mrclam_summary(dataset.stats());
  }
  report_localisation(*filter, &report);
  print_summary(report);
  if (!have_truth && !truth_lm.empty()) {
    // A data set without pose truth still has a landmark truth: besides the map in the frame
    // its start pose gave it (above), the map registered onto the truth (its shape).
    const std::vector<eval::EstLandmark> est = estimated_map(*filter);
    const eval::Rigid2 reg = eval::register_map(truth_lm, est, eval::Rigid2{});
    const eval::MapScore m = eval::score_map(truth_lm, est, &reg);
    std::printf(
        "map registered onto the truth (%.4f rad, %.3f m, %.3f m): map RMSE %.4f m, "
        "found %d, spurious %d\n",
        reg.theta_rad, reg.tx_m, reg.ty_m, m.map_rmse_m, m.landmarks_found, m.landmarks_spurious);
    report.json["map_registered"] = {
        {"map_rmse_m", std::isfinite(m.map_rmse_m) ? nlohmann::json(m.map_rmse_m) : nullptr},
        {"landmarks_found", m.landmarks_found},
        {"landmarks_spurious", m.landmarks_spurious},
        {"theta_rad", reg.theta_rad},
        {"tx_m", reg.tx_m},
        {"ty_m", reg.ty_m}};
  }
  print_warnings(report, kCmd);
  const uint64_t offset_us = is_mrclam ? dataset.time_origin_us() : 0;
  if (!write_trajectories(runner, trajectory_file, truth_trajectory_file, offset_us,
                          "poleslam replay " + input, &err)) {
    return fail(kCmd, err, 1);
  }
  if (!plot_file.empty() &&
      !write_plot(plot_file, "poleslam replay: " + input, {}, runner, *filter, truth_lm, &err)) {
    return fail(kCmd, err, 1);
  }
  if (!save_map_if_asked(loc, *filter, &err)) return fail(kCmd, err, 1);
  if (json) std::printf("%s\n", report.json.dump().c_str());
  return exit_code(report);
}

CommandRegistrar reg(kCmd, "replay a text log or a MRCLAM data set through the filter", &run);

}  // namespace
}  // namespace poleslam::cli
