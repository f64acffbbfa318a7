// `poleslam mrclam-stats DIR --robot N`: noise models of a MRCLAM robot measured against its
// ground truth (mrclam/stats.hpp; the figures and how they became settings: docs/mrclam.md).
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <string>

#include <nlohmann/json.hpp>

#include "command.hpp"
#include "mrclam/stats.hpp"
#include "report.hpp"

namespace poleslam::cli {
namespace {

constexpr const char* kCmd = "mrclam-stats";

nlohmann::json spread_json(const mrclam::Spread& s) {
  return {
      {"n", s.n}, {"mean", s.mean}, {"sd", s.sd}, {"median", s.median}, {"robust_sd", s.robust_sd}};
}

nlohmann::json bins_json(const std::vector<mrclam::DetectionBin>& bins) {
  nlohmann::json a = nlohmann::json::array();
  for (const mrclam::DetectionBin& b : bins) {
    a.push_back({{"lo", b.lo}, {"hi", b.hi}, {"in_view", b.in_view}, {"detected", b.detected}});
  }
  return a;
}

nlohmann::json report_json(const mrclam::DatasetReport& r) {
  const mrclam::MeasurementStats& m = r.measurement;
  const mrclam::MotionStats& o = r.motion;
  nlohmann::json mj = {{"detections", m.detections},
                       {"outliers", m.outliers},
                       {"range_all_m", spread_json(m.range_all_m)},
                       {"bearing_all_rad", spread_json(m.bearing_all_rad)},
                       {"range_m", spread_json(m.range_m)},
                       {"bearing_rad", spread_json(m.bearing_rad)},
                       {"range_sd_intercept_m", m.range_sd_intercept_m},
                       {"range_sd_per_m", m.range_sd_per_m},
                       {"mount_x_m", m.mount_x_m},
                       {"mount_y_m", m.mount_y_m},
                       {"mount_yaw_rad", m.mount_yaw_rad},
                       {"mount_range_sd_m", m.mount_range_sd_m},
                       {"mount_bearing_sd_rad", m.mount_bearing_sd_rad},
                       {"clock_offset_s", m.clock_offset_s},
                       {"clock_offset_se_s", m.clock_offset_se_s},
                       {"max_range_m", m.max_range_m},
                       {"max_abs_bearing_rad", m.max_abs_bearing_rad},
                       {"detection_by_range", bins_json(m.detection_by_range)},
                       {"detection_by_bearing", bins_json(m.detection_by_bearing)}};
  mj["by_range"] = nlohmann::json::array();
  for (const mrclam::ResidualBin& b : m.by_range) {
    mj["by_range"].push_back({{"lo_m", b.lo},
                              {"hi_m", b.hi},
                              {"range_m", spread_json(b.range_m)},
                              {"bearing_rad", spread_json(b.bearing_rad)}});
  }
  nlohmann::json oj = {{"inputs", o.inputs},
                       {"duration_s", o.duration_s},
                       {"distance_m", o.distance_m},
                       {"rotation_rad", o.rotation_rad},
                       {"mean_dt_s", o.mean_dt_s},
                       {"effective_dt_s", o.effective_dt_s},
                       {"systematic_window_s", o.systematic_window_s},
                       {"w_gain_error", o.w_gain_error},
                       {"w_bias_radps", o.w_bias_radps},
                       {"v_gain_error", o.v_gain_error},
                       {"command_lag_s", o.command_lag_s},
                       {"command_lag_rms_radps", o.command_lag_rms_radps},
                       {"command_no_lag_rms_radps", o.command_no_lag_rms_radps},
                       {"heading_var_per_m", o.heading_var_per_m},
                       {"heading_var_per_rad", o.heading_var_per_rad},
                       {"along_var_per_m", o.along_var_per_m},
                       {"twist_w_abs_radps", o.twist_w_abs_radps},
                       {"twist_v_abs_mps", o.twist_v_abs_mps}};
  oj["windows"] = nlohmann::json::array();
  for (const mrclam::DriftWindow& w : o.windows) {
    oj["windows"].push_back({{"window_s", w.window_s},
                             {"windows", w.windows},
                             {"mean_distance_m", w.mean_distance_m},
                             {"mean_rotation_rad", w.mean_rotation_rad},
                             {"heading_rms_rad", w.heading_rms_rad},
                             {"heading_p95_rad", w.heading_p95_rad},
                             {"along_rms_m", w.along_rms_m},
                             {"lateral_rms_m", w.lateral_rms_m},
                             {"position_rms_m", w.position_rms_m},
                             {"twist_w_rel", w.twist_w_rel},
                             {"twist_w_per_v_rad_per_m", w.twist_w_per_v_rad_per_m},
                             {"twist_v_rel", w.twist_v_rel},
                             {"heading_nees", w.heading_nees}});
  }
  return {{"robot", r.robot}, {"groundtruth", r.groundtruth}, {"measurement", mj}, {"motion", oj}};
}

void print_detection(const char* what, const char* unit,
                     const std::vector<mrclam::DetectionBin>& bins) {
  for (const mrclam::DetectionBin& b : bins) {
    if (b.in_view == 0) continue;
    std::printf("    %s %4.1f-%-4.1f %s: %6lld in view, %5.1f %% detected\n", what, b.lo, b.hi,
                unit, static_cast<long long>(b.in_view),
                100.0 * static_cast<double>(b.detected) / static_cast<double>(b.in_view));
  }
}

void print_measurements(const mrclam::MeasurementStats& m) {
  std::printf("MEASUREMENTS: %lld landmark detections scored, %lld outliers (> 5 robust sd)\n",
              static_cast<long long>(m.detections), static_cast<long long>(m.outliers));
  const char* row =
      "  %-8s range mean %+.4f sd %.4f robust sd %.4f m; bearing mean %+.5f sd %.5f robust sd "
      "%.5f rad\n";
  std::printf(row, "all:", m.range_all_m.mean, m.range_all_m.sd, m.range_all_m.robust_sd,
              m.bearing_all_rad.mean, m.bearing_all_rad.sd, m.bearing_all_rad.robust_sd);
  std::printf(row, "inliers:", m.range_m.mean, m.range_m.sd, m.range_m.robust_sd,
              m.bearing_rad.mean, m.bearing_rad.sd, m.bearing_rad.robust_sd);
  std::printf("  largest range %.3f m, largest |bearing| %.3f rad\n", m.max_range_m,
              m.max_abs_bearing_rad);
  std::printf("  %-11s %6s %9s %8s %8s %10s %9s %9s\n", "true range", "n", "r mean", "r sd",
              "r rob.sd", "b mean", "b sd", "b rob.sd");
  for (const mrclam::ResidualBin& b : m.by_range) {
    std::printf("  %4.1f-%-4.1f m %6lld %+9.4f %8.4f %8.4f %+10.5f %9.5f %9.5f\n", b.lo, b.hi,
                static_cast<long long>(b.range_m.n), b.range_m.mean, b.range_m.sd,
                b.range_m.robust_sd, b.bearing_rad.mean, b.bearing_rad.sd, b.bearing_rad.robust_sd);
  }
  std::printf("  inlier range sd ~ %.4f m + %.4f * range (bins with >= 30 detections)\n",
              m.range_sd_intercept_m, m.range_sd_per_m);
  std::printf(
      "  camera mount fitted: x %+.4f m, y %+.4f m, yaw %+.5f rad (then residual sd: "
      "range %.4f m, bearing %.5f rad)\n",
      m.mount_x_m, m.mount_y_m, m.mount_yaw_rad, m.mount_range_sd_m, m.mount_bearing_sd_rad);
  std::printf(
      "  clock: bearing residual against the commanded turn rate: stamps late by %+.4f s "
      "(standard error %.4f s)\n",
      m.clock_offset_s, m.clock_offset_se_s);
  std::printf("  detection probability (landmarks in view, frames that logged a detection):\n");
  print_detection("range", "m", m.detection_by_range);
  print_detection("|bearing|", "rad", m.detection_by_bearing);
}

void print_motion(const mrclam::MotionStats& o) {
  std::printf(
      "MOTION: %lld twist inputs over %.1f s, %.1f m driven, %.1f rad turned; input dt "
      "mean %.4f s, effective (sum dt^2 / sum dt) %.4f s\n",
      static_cast<long long>(o.inputs), o.duration_s, o.distance_m, o.rotation_rad, o.mean_dt_s,
      o.effective_dt_s);
  std::printf(
      "  systematic (%.0f s windows): turn-rate gain error %+.4f, turn-rate bias %+.5f "
      "rad/s, speed gain error %+.4f\n",
      o.systematic_window_s, o.w_gain_error, o.w_bias_radps, o.v_gain_error);
  std::printf(
      "  drive lag (twist_delay_s): the truth's turn rate follows the commanded one by %.2f s "
      "(r.m.s. difference %.4f rad/s at it, %.4f without)\n",
      o.command_lag_s, o.command_lag_rms_radps, o.command_no_lag_rms_radps);
  std::printf(
      "  random walk (%.0f s windows): heading %.5f rad^2/m (%.4f rad/sqrt(m)) + %.5f "
      "rad^2/rad (%.4f rad/sqrt(rad)); along-track %.6f m^2/m (%.4f m/sqrt(m))\n",
      o.systematic_window_s, o.heading_var_per_m, std::sqrt(std::max(0.0, o.heading_var_per_m)),
      o.heading_var_per_rad, std::sqrt(std::max(0.0, o.heading_var_per_rad)), o.along_var_per_m,
      std::sqrt(std::max(0.0, o.along_var_per_m)));
  std::printf(
      "  dead reckoning from the truth pose over windows, and the filter's twist noise "
      "fitted to them (held per input;\n  twist_w_abs_radps %.4f and twist_v_abs_mps "
      "%.4f fixed):\n",
      o.twist_w_abs_radps, o.twist_v_abs_mps);
  std::printf("  %7s %6s %7s %8s %8s %8s %8s %8s %8s | %7s %8s %7s %5s\n", "window", "n", "dist m",
              "turn rad", "head rms", "head p95", "along m", "lat m", "pos m", "w_rel", "w_per_v",
              "v_rel", "NEES");
  for (const mrclam::DriftWindow& w : o.windows) {
    std::printf(
        "  %6.0fs %6lld %7.3f %8.3f %8.4f %8.4f %8.4f %8.4f %8.4f | %7.4f %8.4f %7.4f "
        "%5.2f\n",
        w.window_s, static_cast<long long>(w.windows), w.mean_distance_m, w.mean_rotation_rad,
        w.heading_rms_rad, w.heading_p95_rad, w.along_rms_m, w.lateral_rms_m, w.position_rms_m,
        w.twist_w_rel, w.twist_w_per_v_rad_per_m, w.twist_v_rel, w.heading_nees);
  }
}

int run(int argc, char** argv) {
  CLI::App app{"Noise models of a MRCLAM robot measured against its ground truth",
               "poleslam mrclam-stats"};
  std::string dir, groundtruth;
  int robot = 1;
  bool json = false;
  mrclam::StatsOptions so;
  app.add_option("DIR", dir, "MRCLAM_DatasetN folder")->required();
  app.add_option("--robot", robot, "robot number")->check(CLI::Range(1, 99));
  app.add_option("--groundtruth", groundtruth, "ground-truth file (default: found in DIR)");
  app.add_option("--max-truth-gap", so.max_truth_gap_s,
                 "seconds between truth rows beyond which no pose is interpolated")
      ->check(CLI::Range(0.001, 60.0));
  app.add_flag("--json", json, "print one JSON object as the last line of stdout");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return parse_exit(app, e);
  }
  mrclam::DatasetOptions o;
  o.dir = dir;
  o.robot = robot;
  o.groundtruth_file = groundtruth;
  mrclam::DatasetReport r;
  std::string err;
  if (!mrclam::compute_stats(o, so, &r, &err)) return fail(kCmd, err, 1);
  std::printf("robot %d, ground truth %s\n\n", r.robot, r.groundtruth.c_str());
  print_measurements(r.measurement);
  std::printf("\n");
  print_motion(r.motion);
  if (json) std::printf("%s\n", report_json(r).dump().c_str());
  return 0;
}

CommandRegistrar reg(kCmd, "noise models of a MRCLAM robot measured against its ground truth",
                     &run);

}  // namespace
}  // namespace poleslam::cli
