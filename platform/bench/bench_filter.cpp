#include "bench_filter.hpp"

#include <algorithm>
#include <chrono>
#include <ctime>
#include <vector>

#include "bench_scenario.hpp"
#if defined(POLESLAM_HAVE_CUDA_BACKEND)
#include "cuda_backend/particle_filter_cuda.hpp"
#endif

namespace poleslam::bench {
namespace {

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

double thread_cpu_us() {
  timespec ts{};
  if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts) != 0) return 0.0;
  return static_cast<double>(ts.tv_sec) * 1e6 + static_cast<double>(ts.tv_nsec) * 1e-3;
}
}  // namespace

bool run_filter_bench(estimator::Filter* filter, estimator::FilterConfig config,
                      int32_t timed_steps, BenchResult* out, const char** why, bool stages) {
  const Scenario sc = make_ring_scenario(timed_steps);
  config.initial_pose = sc.start;
#if defined(POLESLAM_HAVE_CUDA_BACKEND)
  auto* cuda = stages ? dynamic_cast<cuda_backend::ParticleFilterCuda*>(filter) : nullptr;
  if (cuda != nullptr) cuda->set_stage_timing(true);
#else
  (void)stages;
#endif
  std::vector<double> stage[4];
  if (filter->init(config) != estimator::Status::kOk) {
    *why = "filter init failed";
    return false;
  }
  std::vector<double> us;
  std::vector<double> cpu;
  us.reserve(static_cast<size_t>(timed_steps));
  cpu.reserve(static_cast<size_t>(timed_steps));
  double obs = 0.0, lms = 0.0;
  for (size_t i = 0; i < sc.steps.size(); ++i) {
    const ScenarioStep& st = sc.steps[i];
    const double c0 = thread_cpu_us();
    const auto t0 = std::chrono::steady_clock::now();
    const bool ok = filter->predict(st.wheels) == estimator::Status::kOk &&
                    filter->update(st.scan) == estimator::Status::kOk;
    const auto t1 = std::chrono::steady_clock::now();
    const double c1 = thread_cpu_us();
    if (!ok) {
      *why = "filter step failed";
      return false;
    }
    if (static_cast<int32_t>(i) >= sc.warmup_steps) {
      us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
      cpu.push_back(c1 - c0);
      obs += st.scan.count;
      lms += filter->estimate().landmark_count;
#if defined(POLESLAM_HAVE_CUDA_BACKEND)
      cuda_backend::StageTimes t;
      if (cuda != nullptr && cuda->stage_times(&t)) {
        stage[0].push_back(t.predict_us);
        stage[1].push_back(t.update_us);
        stage[2].push_back(t.weights_us);
        if (t.resampled) stage[3].push_back(t.resample_us);
      }
#endif
    }
  }
  out->has_stages = !stage[1].empty();
  out->stage_predict_us = median(stage[0]);
  out->stage_update_us = median(stage[1]);
  out->stage_weights_us = median(stage[2]);
  out->stage_resample_us = median(stage[3]);
  out->resampling_steps = static_cast<int32_t>(stage[3].size());
  const uint64_t resamples = filter->stats().resamples;
  std::vector<double> sorted = us;
  std::sort(sorted.begin(), sorted.end());
  std::sort(cpu.begin(), cpu.end());
  out->median_cpu_us = cpu.empty() ? 0.0 : cpu[cpu.size() / 2];
  out->particles = config.particles;
  out->threads = config.threads;
  out->steps = static_cast<int32_t>(us.size());
  out->median_step_us = sorted.empty() ? 0.0 : sorted[sorted.size() / 2];
  out->p99_step_us =
      sorted.empty() ? 0.0 : sorted[std::min(sorted.size() - 1, sorted.size() * 99 / 100)];
  double sum = 0.0;
  for (double v : us) sum += v;
  out->mean_step_us = us.empty() ? 0.0 : sum / static_cast<double>(us.size());
  out->mean_observations = us.empty() ? 0.0 : obs / static_cast<double>(us.size());
  out->mean_landmarks = us.empty() ? 0.0 : lms / static_cast<double>(us.size());
  out->resamples = resamples;
  return true;
}

}  // namespace poleslam::bench
