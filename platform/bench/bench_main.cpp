// poleslam-bench: the filter benchmark without CLI11/JSON libraries, so it builds on the GPU
// machine from header-only dependencies (POLESLAM_CORE_ONLY). `poleslam bench` is the same
// measurement behind the full CLI.
//
//   poleslam-bench [--particles N[,N...]] [--mode thesis|fastslam1|fastslam2] [--threads T[,T...]]
//                  [--backend cpu|cuda] [--cpu-isa auto|baseline|avx2] [--steps S] [--seed S]
//                  [--stages]
// Prints one JSON object per configuration, then a table. --stages (CUDA backend): median GPU
// time of each stage (predict, update, weights; resample over the steps that resampled).
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "backend_factory.hpp"
#include "bench_filter.hpp"

namespace {

bool parse_list(const char* s, std::vector<long>* out) {
  out->clear();
  std::string str(s);
  size_t pos = 0;
  while (pos <= str.size()) {
    const size_t comma = str.find(',', pos);
    const std::string item =
        str.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos);
    char* end = nullptr;
    const long v = std::strtol(item.c_str(), &end, 10);
    if (item.empty() || *end != '\0' || v <= 0) return false;
    out->push_back(v);
    if (comma == std::string::npos) break;
    pos = comma + 1;
  }
  return !out->empty();
}

int usage() {
  std::fprintf(stderr,
               "usage: poleslam-bench [--particles N[,N..]] [--mode thesis|fastslam1|fastslam2] "
               "[--threads T[,T..]] [--backend cpu|cuda] [--cpu-isa auto|baseline|avx2] "
               "[--steps S] [--seed S] [--stages]\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace poleslam;
  std::vector<long> particles = {1024};
  std::vector<long> threads = {1};
  std::string mode = "fastslam1";
  std::string backend = "cpu";
  estimator::CpuIsa isa = estimator::CpuIsa::kAuto;
  long steps = 300;
  long seed = 1;
  bool stages = false;
  for (int i = 1; i < argc; ++i) {
    const char* a = argv[i];
    const char* v = i + 1 < argc ? argv[i + 1] : nullptr;
    std::vector<long> one;
    if (std::strcmp(a, "--particles") == 0 && v && parse_list(v, &particles)) {
      ++i;
    } else if (std::strcmp(a, "--threads") == 0 && v && parse_list(v, &threads)) {
      ++i;
    } else if (std::strcmp(a, "--mode") == 0 && v &&
               (std::strcmp(v, "thesis") == 0 || std::strcmp(v, "fastslam1") == 0 ||
                std::strcmp(v, "fastslam2") == 0)) {
      mode = v;
      ++i;
    } else if (std::strcmp(a, "--backend") == 0 && v) {
      backend = v;
      ++i;
    } else if (std::strcmp(a, "--cpu-isa") == 0 && v && bench::parse_cpu_isa(v, &isa)) {
      ++i;
    } else if (std::strcmp(a, "--steps") == 0 && v && parse_list(v, &one) && one.size() == 1) {
      steps = one[0];
      ++i;
    } else if (std::strcmp(a, "--seed") == 0 && v && parse_list(v, &one) && one.size() == 1) {
      seed = one[0];
      ++i;
    } else if (std::strcmp(a, "--stages") == 0) {
      stages = true;
    } else {
      std::fprintf(stderr, "poleslam-bench: bad or incomplete option '%s'\n", a);
      return usage();
    }
  }
  struct Row {
    long particles, threads;
    bench::BenchResult r;
    std::string isa;
  };
  std::vector<Row> rows;
  for (long m : particles) {
    for (long t : threads) {
      std::string why;
      auto filter = bench::make_filter(backend, &why, isa);
      if (!filter) {
        std::fprintf(stderr, "poleslam-bench: %s\n", why.c_str());
        return 77;  // "skipped" for scripts: the backend is not available here
      }
      estimator::FilterConfig c;
      c.mode = mode == "thesis"      ? estimator::Mode::kThesis
               : mode == "fastslam2" ? estimator::Mode::kFastSlam2
                                     : estimator::Mode::kFastSlam1;
      c.particles = static_cast<int32_t>(m);
      c.threads = static_cast<int32_t>(t);
      c.seed = static_cast<uint64_t>(seed);
      bench::BenchResult r;
      const char* err = nullptr;
      if (!bench::run_filter_bench(filter.get(), c, static_cast<int32_t>(steps), &r, &err,
                                   stages)) {
        std::fprintf(stderr, "poleslam-bench: %s (particles %ld)\n", err, m);
        return 1;
      }
      std::printf(
          "{\"particles\":%ld,\"mode\":\"%s\",\"backend\":\"%s\",\"cpu_isa\":\"%s\","
          "\"threads\":%ld,\"steps\":%d,"
          "\"median_step_us\":%.2f,\"p99_step_us\":%.2f,\"mean_step_us\":%.2f,\"median_cpu_us\":%."
          "2f,"
          "\"mean_observations\":%.2f,\"mean_landmarks\":%.2f,\"resamples\":%llu}\n",
          m, mode.c_str(), filter->backend_name(), bench::filter_cpu_isa(*filter), t, r.steps,
          r.median_step_us, r.p99_step_us, r.mean_step_us, r.median_cpu_us, r.mean_observations,
          r.mean_landmarks, static_cast<unsigned long long>(r.resamples));
      if (r.has_stages) {
        std::printf(
            "{\"particles\":%ld,\"mode\":\"%s\",\"stage_predict_us\":%.2f,\"stage_update_us\":%.2f,"
            "\"stage_weights_us\":%.2f,\"stage_resample_us\":%.2f,\"resampling_steps\":%d}\n",
            m, mode.c_str(), r.stage_predict_us, r.stage_update_us, r.stage_weights_us,
            r.stage_resample_us, r.resampling_steps);
      }
      std::fflush(stdout);
      rows.push_back(Row{m, t, r, bench::filter_cpu_isa(*filter)});
    }
  }
  std::printf("\n%-10s %-9s %-7s %-8s %-8s %12s %12s %12s %6s %6s\n", "particles", "mode",
              "backend", "isa", "threads", "median_us", "p99_us", "cpu_us", "obs", "lm");
  for (const Row& row : rows) {
    std::printf("%-10ld %-9s %-7s %-8s %-8ld %12.1f %12.1f %12.1f %6.2f %6.2f\n", row.particles,
                mode.c_str(), backend.c_str(), row.isa.c_str(), row.threads, row.r.median_step_us,
                row.r.p99_step_us, row.r.median_cpu_us, row.r.mean_observations,
                row.r.mean_landmarks);
  }
  for (const Row& row : rows) {
    if (!row.r.has_stages) continue;
    std::printf(
        "  stage us %-9ld predict %8.1f update %8.1f weights %8.1f resample %8.1f (%d "
        "resampling steps)\n",
        row.particles, row.r.stage_predict_us, row.r.stage_update_us, row.r.stage_weights_us,
        row.r.stage_resample_us, row.r.resampling_steps);
  }
  return 0;
}
