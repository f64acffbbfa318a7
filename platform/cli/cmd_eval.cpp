// `poleslam eval --suite FILE`: the unseen-world suite (docs/eval.md). Every world x seed x
// noise scale through the product loop, median and worst over seeds, goals checked.
#include <unistd.h>
#include <CLI/CLI.hpp>
#include <cstdio>
#include <string>
#include <vector>

#include "backend_factory.hpp"
#include "command.hpp"
#include "report.hpp"
#include "settings/filter_settings.hpp"
#include "suite/evaluate.hpp"
#include "suite/suite_file.hpp"

namespace poleslam::cli {
namespace {

constexpr const char* kCmd = "eval";

int run(int argc, char** argv) {
  CLI::App app{
      "Run a suite of worlds over seeds and noise scales; report median and worst, "
      "check the goals",
      "poleslam eval"};
  std::string suite_file, seeds_text, mode_text, scales_text, log_dir, config_file;
  std::string backend = "cpu";
  int particles = 0, threads = 1;
  bool json = false, no_goals = false;
  std::vector<std::string> params;
  app.add_option("--suite", suite_file, "suite YAML (platform/sim/suite/*.yaml)")->required();
  app.add_option("--seeds", seeds_text, "seeds instead of the suite's: 1-10, 1,3,5, 1-3,7");
  app.add_option("--particles", particles, "particle count instead of the suite's")
      ->check(CLI::Range(1, 4194304));
  app.add_option("--mode", mode_text, "the filter's mode instead of the suite's (setting mode)");
  app.add_option("--noise-scale", scales_text,
                 "filter sensor noise = the world's true noise x each scale: 0.5,1,2");
  app.add_option("--config", config_file,
                 "filter settings for every run: a YAML file with a filter: mapping "
                 "(docs/config.md), applied after the world's settings and the scaled noise");
  app.add_option("--param", params,
                 "a filter setting NAME=VALUE for every run (repeatable; applied after --config)");
  app.add_option("--backend", backend, "cpu | cuda (every run's filter; several runs share a GPU)")
      ->check(CLI::IsMember({"cpu", "cuda"}));
  app.add_option("--threads", threads, "runs in parallel (each filter uses one thread)")
      ->check(CLI::Range(1, 256));
  app.add_option("--write-logs", log_dir, "write one text log per world and seed into DIR");
  app.add_flag("--no-goals", no_goals, "only report; do not check the suite's goals");
  app.add_flag("--json", json, "print one JSON object (every run's scores) as the last line");
  app.footer(
      "exit codes: 0 every goal passed; 1 a goal failed or a run failed (both listed); 2 bad "
      "option, suite file, world file or setting");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return parse_exit(app, e);
  }

  suite::Suite s;
  std::string err;
  if (!suite::load_suite(suite_file, &s, &err)) return fail(kCmd, err, kExitUsage);
  if (!seeds_text.empty() && !suite::parse_seed_list(seeds_text, &s.seeds, &err)) {
    return fail(kCmd, "--seeds: " + err, kExitUsage);
  }
  if (!scales_text.empty() && !suite::parse_scale_list(scales_text, &s.noise_scales, &err)) {
    return fail(kCmd, "--noise-scale: " + err, kExitUsage);
  }
  if (particles > 0) s.particles = particles;
  if (!mode_text.empty()) {
    estimator::FilterConfig m;
    if (!settings::apply("mode", mode_text, "--mode", &m, &err)) return fail(kCmd, err, kExitUsage);
    s.mode = m.mode;
  }
  if (no_goals) {
    for (suite::SuiteWorld& w : s.worlds) w.goals.clear();
  }
  // The same settings for every run, after the world's: --config, then --param. A bad file,
  // name or value fails here, before any run starts.
  auto configure = [&config_file, &params](estimator::FilterConfig* cfg, std::string* why) {
    return (config_file.empty() || settings::apply_yaml_file(config_file, cfg, why)) &&
           settings::apply_param_items(params, cfg, why);
  };
  estimator::FilterConfig probe;
  if (!configure(&probe, &err)) return fail(kCmd, err, kExitUsage);

  suite::EvalOptions opt;
  opt.threads = threads;
  {
    // A backend that cannot be made (no GPU, no CUDA in this build) is a usage error now, not
    // one failed run per world.
    std::string why;
    if (!bench::make_filter(backend, &why)) return fail(kCmd, why, kExitUsage);
  }
  if (backend != "cpu") {
    opt.make_filter = [backend](std::string* why) { return bench::make_filter(backend, why); };
  }
  opt.log_dir = log_dir;
  if (!config_file.empty() || !params.empty()) opt.configure = configure;
  if (isatty(STDERR_FILENO) != 0) {
    opt.progress = [](size_t done, size_t total) {
      std::fprintf(stderr, "\reval: %zu of %zu runs", done, total);
      if (done == total) std::fprintf(stderr, "\n");
    };
  }
  const suite::EvalResult result = suite::evaluate(s, opt);
  std::fputs(suite::text_report(s, result).c_str(), stdout);
  if (json) std::printf("%s\n", suite::json_report(s, result).dump().c_str());
  return result.passed() ? kExitOk : kExitFailure;
}

CommandRegistrar reg(kCmd, "run a suite of worlds over seeds and noise scales, check goals", &run);

}  // namespace
}  // namespace poleslam::cli
