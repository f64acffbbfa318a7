// `poleslam replay LOG`: runs the filter over a recorded or simulated text log
// (docs/log_format.md) and scores it when the log carries truth.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "backend_factory.hpp"
#include "command.hpp"
#include "logio/log.hpp"
#include "pipeline/slam_runner.hpp"
#include "report.hpp"
#include "settings/filter_settings.hpp"

namespace poleslam::cli {
namespace {

constexpr const char* kCmd = "replay";

int run(int argc, char** argv) {
  CLI::App app{"Replay a text log through the filter", "poleslam replay"};
  std::string log_file, plot_file, backend = "cpu";
  bool json = false;
  FilterOptions opts;
  app.add_option("LOG", log_file, "log file")->required();
  opts.add_to(&app);
  app.add_option("--backend", backend, "cpu | cuda")->check(CLI::IsMember({"cpu", "cuda"}));
  app.add_option("--plot", plot_file, "write truth, estimate and map as SVG");
  app.add_flag("--json", json, "print one JSON object as the last line of stdout");
  app.footer(kExitCodesHelp);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }

  // Read and validate the whole log first: a malformed line (a misspelled param included) fails
  // before any filtering.
  logio::LogReader reader;
  std::string err;
  if (!reader.open(log_file, &err)) return fail(kCmd, err, 1);
  std::vector<logio::Record> records;
  for (;;) {
    logio::Record r;
    const logio::ReadStatus st = reader.next(&r, &err);
    if (st == logio::ReadStatus::kError) return fail(kCmd, err, 1);
    if (st == logio::ReadStatus::kEnd) break;
    records.push_back(std::move(r));
  }

  // Lowest first: defaults, the start at the first truth pose, the log's param lines, --config,
  // --param and the shorthands.
  estimator::FilterConfig cfg;
  std::vector<eval::TrueLandmark> truth_lm;
  for (const logio::Record& r : records) {
    if (r.type == logio::RecordType::kTruth) {
      cfg.initial_pose =
          estimator::Pose2{static_cast<float>(r.truth.x_m), static_cast<float>(r.truth.y_m),
                           static_cast<float>(r.truth.theta_rad)};
      break;
    }
  }
  for (const logio::Record& r : records) {
    if (r.type == logio::RecordType::kParam) {
      if (!settings::apply(r.param.name, r.param.value, log_file + ":" + std::to_string(r.line),
                           &cfg, &err)) {
        return fail(kCmd, err, 1);
      }
    } else if (r.type == logio::RecordType::kLandmark) {
      truth_lm.push_back(eval::TrueLandmark{r.landmark.id, r.landmark.x_m, r.landmark.y_m});
    }
  }
  if (!opts.apply(&cfg, &err)) return fail(kCmd, err, kExitUsage);
  estimator::SettingError bad;
  if (estimator::validate_settings(cfg, &bad) != estimator::Status::kOk) {
    return fail(kCmd, bad.text, kExitUsage);
  }
  std::string why;
  std::unique_ptr<estimator::Filter> filter = bench::make_filter(backend, &why);
  if (!filter) return fail(kCmd, why, 1);
  if (filter->init(cfg) != estimator::Status::kOk) return fail(kCmd, "filter init failed", 1);

  pipeline::SlamRunner runner(filter.get());
  const size_t n = records.size();
  size_t next_report = n / 10;
  for (size_t i = 0; i < n; ++i) {
    const logio::Record& r = records[i];
    switch (r.type) {
      case logio::RecordType::kOdom:
        runner.on_odom(logio::seconds_to_us(r.odom.t_s), r.odom.left_rad, r.odom.right_rad);
        break;
      case logio::RecordType::kTwist:
        runner.on_twist(logio::seconds_to_us(r.twist.t_s), r.twist.v_mps, r.twist.omega_radps);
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
    if (n > 100000 && i >= next_report) {
      std::fprintf(stderr, "replay: %zu%%\n", 100 * i / n);
      next_report += n / 10;
    }
  }
  runner.finish();
  RunReport report = make_report(runner, *filter, truth_lm, &reader.stats());
  report.json["log"] = log_file;
  print_summary(report);
  print_warnings(report, kCmd);
  if (!plot_file.empty() &&
      !write_plot(plot_file, "poleslam replay: " + log_file, {}, runner, *filter, truth_lm, &err)) {
    return fail(kCmd, err, 1);
  }
  if (json) std::printf("%s\n", report.json.dump().c_str());
  return exit_code(report);
}

CommandRegistrar reg(kCmd, "replay a text log through the filter and score it", &run);

}  // namespace
}  // namespace poleslam::cli
