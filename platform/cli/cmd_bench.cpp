// `poleslam bench`: median and p99 time per filter step on the synthetic ring world
// (8 observations per scan, 20 landmarks per particle). Figures, not pass/fail.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>

#include "backend_factory.hpp"
#include "bench_filter.hpp"
#include "command.hpp"
#include "pipeline/slam_runner.hpp"
#include "report.hpp"

namespace poleslam::cli {
namespace {

constexpr const char* kCmd = "bench";

int run(int argc, char** argv) {
  CLI::App app{"Time filter steps on the synthetic benchmark world", "poleslam bench"};
  std::string backend = "cpu", isa_text = "auto";
  int steps = 300;
  bool json = false;
  bool stages = false;
  FilterOptions opts;
  opts.add_to(&app);
  app.add_option("--backend", backend, "cpu | cuda")->check(CLI::IsMember({"cpu", "cuda"}));
  app.add_option("--cpu-isa", isa_text, "CPU backend instruction set: auto | baseline | avx2")
      ->check(CLI::IsMember({"auto", "baseline", "avx2"}));
  app.add_option("--steps", steps, "timed steps after the warm-up lap")
      ->check(CLI::Range(1, 1000000));
  app.add_flag("--json", json, "print one JSON object as the last line of stdout");
  app.add_flag("--stages", stages,
               "CUDA backend: median GPU time per stage (predict, update, weights, resample)");
  app.footer(kExitCodesHelp);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return parse_exit(app, e);
  }
  // The benchmark's own default is 1,024 particles (a multiple of the reduction block).
  estimator::FilterConfig cfg;
  cfg.particles = 1024;
  std::string err_text;
  if (!opts.apply(&cfg, &err_text)) return fail(kCmd, err_text, kExitUsage);
  estimator::SettingError bad;
  if (estimator::validate_settings(cfg, &bad) != estimator::Status::kOk) {
    return fail(kCmd, bad.text, kExitUsage);
  }
  const std::string mode_text = pipeline::mode_name(cfg.mode);
  const int particles = cfg.particles;
  const int threads = cfg.threads;
  std::string why;
  estimator::CpuIsa isa = estimator::CpuIsa::kAuto;
  bench::parse_cpu_isa(isa_text, &isa);  // checked by CLI11 above
  auto filter = bench::make_filter(backend, &why, isa);
  if (!filter) return fail(kCmd, why, 1);
  std::fprintf(stderr, "bench: %s, %d particles, %d threads, %s backend, %d steps...\n",
               mode_text.c_str(), particles, threads, backend.c_str(), steps);
  bench::BenchResult r;
  const char* err = nullptr;
  if (!bench::run_filter_bench(filter.get(), cfg, steps, &r, &err, stages)) {
    return fail(kCmd, err, 1);
  }
  std::printf(
      "%s %d particles, %s (isa %s), %d thread(s): median %.1f us/step, p99 %.1f us/step, "
      "median CPU %.1f us/step (%d steps, %.1f observations/scan, %.1f landmarks)\n",
      mode_text.c_str(), particles, filter->backend_name(), bench::filter_cpu_isa(*filter), threads,
      r.median_step_us, r.p99_step_us, r.median_cpu_us, r.steps, r.mean_observations,
      r.mean_landmarks);
  if (r.has_stages) {
    std::printf(
        "GPU stages (median us): predict %.1f, update %.1f, weights %.1f, resample %.1f "
        "(over %d resampling steps)\n",
        r.stage_predict_us, r.stage_update_us, r.stage_weights_us, r.stage_resample_us,
        r.resampling_steps);
  }
  if (json) {
    nlohmann::json j;
    j["particles"] = particles;
    j["mode"] = mode_text;
    j["backend"] = filter->backend_name();
    j["cpu_isa"] = bench::filter_cpu_isa(*filter);
    j["threads"] = threads;
    j["median_step_us"] = r.median_step_us;
    j["p99_step_us"] = r.p99_step_us;
    j["mean_step_us"] = r.mean_step_us;
    j["median_cpu_us"] = r.median_cpu_us;
    j["steps"] = r.steps;
    j["observations_per_scan"] = r.mean_observations;
    j["landmarks_per_particle"] = r.mean_landmarks;
    j["resamples"] = r.resamples;
    if (r.has_stages) {
      j["stage_predict_us"] = r.stage_predict_us;
      j["stage_update_us"] = r.stage_update_us;
      j["stage_weights_us"] = r.stage_weights_us;
      j["stage_resample_us"] = r.stage_resample_us;
      j["resampling_steps"] = r.resampling_steps;
    }
    std::printf("%s\n", j.dump().c_str());
  }
  return 0;
}

CommandRegistrar reg(kCmd, "time filter steps (median, p99) on a synthetic world", &run);

}  // namespace
}  // namespace poleslam::cli
