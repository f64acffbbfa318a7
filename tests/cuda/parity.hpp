// tests/cuda/parity.hpp: comparing the CUDA backend with the CPU backend step by step.
//
// Both backends run the same per-particle functions with the same Philox draws, IEEE arithmetic
// without contraction (host -ffp-contract=off, device --fmad=false), the same shared
// implementations of every transcendental (estimator/fast_math.hpp) and the same fixed-point
// resampling (estimator/resample.hpp). So the particles, their ancestors, Neff, the resampling
// decisions, the best particle and its map are bit-identical; only the weighted mean and
// covariance differ, because the GPU adds the same terms in another (fixed) order.
#pragma once

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include "cuda_backend/particle_filter_cuda.hpp"
#include "estimator/angle.hpp"
#include "estimator/particle_filter_cpu.hpp"
#include "test_support.hpp"

namespace poleslam::test {

// ---------------------------------------------------------------------------------------------
// Named tolerances: only the weighted means and covariances have one. Everything else must be
// equal bit for bit.
// ---------------------------------------------------------------------------------------------

/// Weighted mean position: the same double terms summed in another order, then rounded to float.
/// A float ulp at 20 m is 1.9e-6 m; 1e-5 m allows a few ulp and is 1,000x below the sensor noise.
constexpr double kCpuGpuMeanToleranceM = 1e-5;
/// Weighted mean heading: ulp of pi is 2.4e-7 rad.
constexpr double kCpuGpuMeanHeadingToleranceRad = 2e-6;
/// Covariance entries relative to the position variance: the GPU forms them in one pass of
/// moments about the best particle (sum w (u - U)(v - V) = S_uv - V D_u - U D_v + U V W), the CPU
/// in a second pass about the mean; both in double.
constexpr double kCpuGpuCovRelTolerance = 1e-6;

/// True when a GPU is usable; otherwise the case is skipped (request_skip: the executable exits
/// 77). Once a GPU has served this process, losing it is a failure, not a skip: a kernel fault
/// (a misaligned or illegal address) leaves a sticky error that makes every later CUDA call
/// fail, and the cases after the faulting one would otherwise count as passed without running
/// (an H100 run of 2026-12-25 showed 6 such cases behind FastSLAM 2.0's misaligned load).
inline bool gpu_available() {
  static bool seen = false;
  std::string why;
  if (cuda_backend::cuda_device_available(&why)) {
    seen = true;
    return true;
  }
  if (seen) {
    FAIL(
        "the GPU served earlier cases of this run and fails now (a sticky error from an earlier "
        "case?): "
        << why);
  }
  static std::string reason;
  reason = "no usable CUDA device: " + why;
  request_skip(reason.c_str());
  return false;
}

/// The first field where two particles differ ("" when bit-identical).
inline std::string particle_difference(const estimator::Particle& a, const estimator::Particle& b) {
  if (std::memcmp(&a, &b, sizeof a) == 0) return "";
  std::ostringstream o;
  o.precision(9);
  auto same = [](const void* x, const void* y, size_t n) { return std::memcmp(x, y, n) == 0; };
  if (!same(&a.pose, &b.pose, sizeof a.pose)) {
    o << "pose (" << a.pose.x_m << ", " << a.pose.y_m << ", " << a.pose.theta_rad << ") vs ("
      << b.pose.x_m << ", " << b.pose.y_m << ", " << b.pose.theta_rad << ")";
  } else if (!same(&a.log_w, &b.log_w, sizeof a.log_w)) {
    o << "log_w " << a.log_w << " vs " << b.log_w;
  } else if (a.n != b.n) {
    o << "landmark count " << a.n << " vs " << b.n;
  } else {
    for (int k = 0; k < estimator::kMaxLandmarks; ++k) {
      const bool eq = a.lx[k] == b.lx[k] && a.ly[k] == b.ly[k] && a.pxx[k] == b.pxx[k] &&
                      a.pxy[k] == b.pxy[k] && a.pyy[k] == b.pyy[k] && a.seen[k] == b.seen[k] &&
                      a.misses[k] == b.misses[k] && a.last_seen[k] == b.last_seen[k] &&
                      a.id[k] == b.id[k];
      if (!eq) {
        o << "landmark slot " << k << ": (" << a.lx[k] << ", " << a.ly[k] << ", P " << a.pxx[k]
          << " " << a.pxy[k] << " " << a.pyy[k] << ", seen " << a.seen[k] << ", misses "
          << a.misses[k] << ", last " << a.last_seen[k] << ", id " << a.id[k] << ") vs (" << b.lx[k]
          << ", " << b.ly[k] << ", P " << b.pxx[k] << " " << b.pxy[k] << " " << b.pyy[k]
          << ", seen " << b.seen[k] << ", misses " << b.misses[k] << ", last " << b.last_seen[k]
          << ", id " << b.id[k] << ")";
        break;
      }
    }
    if (o.str().empty()) o << "bytes of an unused landmark slot";
  }
  return o.str();
}

/// What a parity run saw: the first difference of each kind (empty: none) and the largest
/// differences of the toleranced quantities.
struct Parity {
  int steps = 0;
  int resamples = 0;
  std::string first_particle;  ///< "step S particle I: field ..."
  std::string first_ancestor;
  std::string first_estimate;  ///< Neff, resampled, best, map (exact quantities)
  double mean_m = 0.0;
  double heading_rad = 0.0;
  double cov_rel = 0.0;

  bool exact() const {
    return first_particle.empty() && first_ancestor.empty() && first_estimate.empty();
  }
  void print(const char* what) const {
    MESSAGE(
        std::string(what) << ": " << steps << " steps, " << resamples << " resamplings; particles "
                          << (first_particle.empty() ? "equal" : first_particle) << "; ancestors "
                          << (first_ancestor.empty() ? "equal" : first_ancestor) << "; estimates "
                          << (first_estimate.empty() ? "equal" : first_estimate) << "; max |mean| "
                          << mean_m << " m, |heading| " << heading_rad << " rad, cov rel "
                          << cov_rel);
  }
};

/// Compares one step's estimates (the exact fields and the toleranced ones).
inline void compare_estimates(const estimator::Estimate& a, const estimator::Estimate& b, int step,
                              Parity* p) {
  p->mean_m = std::max(
      p->mean_m, std::hypot(double(a.pose.x_m) - b.pose.x_m, double(a.pose.y_m) - b.pose.y_m));
  p->heading_rad =
      std::max(p->heading_rad,
               std::fabs(estimator::wrap_angle(double(a.pose.theta_rad) - b.pose.theta_rad)));
  const double scale = std::max(1e-30, std::fabs(a.cov[0][0]) + std::fabs(a.cov[1][1]));
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      p->cov_rel = std::max(p->cov_rel, std::fabs(a.cov[r][c] - b.cov[r][c]) / scale);
    }
  }
  if (!p->first_estimate.empty()) return;
  std::ostringstream o;
  o.precision(17);
  if (a.neff != b.neff) o << "neff " << a.neff << " vs " << b.neff;
  if (a.resampled != b.resampled) o << " resampled " << a.resampled << " vs " << b.resampled;
  if (a.best_particle != b.best_particle) {
    o << " best " << a.best_particle << " vs " << b.best_particle;
  }
  if (a.stamp_us != b.stamp_us) o << " stamp " << a.stamp_us << " vs " << b.stamp_us;
  if (a.landmark_count != b.landmark_count) {
    o << " map size " << a.landmark_count << " vs " << b.landmark_count;
  } else if (std::memcmp(a.map, b.map, sizeof(a.map[0]) * size_t(a.landmark_count)) != 0) {
    o << " map entries";
  }
  if (!o.str().empty()) p->first_estimate = "step " + std::to_string(step) + ":" + o.str();
}

/// Compares every particle (and after a resampling every ancestor) of the two backends.
inline void compare_particles(const estimator::ParticleFilterCpu& cpu,
                              const cuda_backend::ParticleFilterCuda& gpu, bool resampled, int step,
                              Parity* p) {
  const int32_t m = cpu.particle_count();
  if (p->first_particle.empty()) {
    std::vector<estimator::Particle> g(static_cast<size_t>(m));
    REQUIRE(gpu.download_particles(g.data(), m) == estimator::Status::kOk);
    for (int32_t i = 0; i < m; ++i) {
      const std::string d = particle_difference(cpu.particles()[i], g[static_cast<size_t>(i)]);
      if (!d.empty()) {
        p->first_particle =
            "step " + std::to_string(step) + " particle " + std::to_string(i) + ": " + d;
        break;
      }
    }
  }
  if (resampled && p->first_ancestor.empty()) {
    std::vector<int32_t> a(static_cast<size_t>(m));
    REQUIRE(gpu.download_ancestors(a.data(), m) == estimator::Status::kOk);
    for (int32_t i = 0; i < m; ++i) {
      if (a[static_cast<size_t>(i)] != cpu.ancestors()[i]) {
        p->first_ancestor = "step " + std::to_string(step) + " particle " + std::to_string(i) +
                            ": " + std::to_string(cpu.ancestors()[i]) + " vs " +
                            std::to_string(a[static_cast<size_t>(i)]);
        break;
      }
    }
  }
}

/// A GPU call that fails names its step and the CUDA call, error, file and line (last_error()):
/// a device run is scarce, and its log must say what went wrong without a second one.
inline void require_gpu_ok(estimator::Status s, const cuda_backend::ParticleFilterCuda& gpu,
                           const char* what, int step) {
  if (s != estimator::Status::kOk) {
    FAIL("GPU " << what << " at step " << step << ": " << estimator::to_string(s) << ": "
                << gpu.last_error());
  }
}

/// Runs `steps` (each with .wheels and .scan) through both backends initialised with `c`,
/// comparing every `particle_every` steps (and at every resampling) particle by particle.
template <typename Steps>
Parity run_parity(estimator::ParticleFilterCpu* cpu, cuda_backend::ParticleFilterCuda* gpu,
                  const estimator::FilterConfig& c, const Steps& steps, int particle_every = 1) {
  REQUIRE(cpu->init(c) == estimator::Status::kOk);
  require_gpu_ok(gpu->init(c), *gpu, "init", 0);
  Parity p;
  compare_particles(*cpu, *gpu, false, 0, &p);
  for (const auto& s : steps) {
    REQUIRE(cpu->predict(s.wheels) == estimator::Status::kOk);
    require_gpu_ok(gpu->predict(s.wheels), *gpu, "predict", p.steps + 1);
    REQUIRE(cpu->update(s.scan) == estimator::Status::kOk);
    require_gpu_ok(gpu->update(s.scan), *gpu, "update", p.steps + 1);
    ++p.steps;
    const bool rs = cpu->estimate().resampled;
    p.resamples += rs ? 1 : 0;
    compare_estimates(cpu->estimate(), gpu->estimate(), p.steps, &p);
    if (rs || p.steps % particle_every == 0) compare_particles(*cpu, *gpu, rs, p.steps, &p);
  }
  compare_particles(*cpu, *gpu, false, p.steps, &p);
  return p;
}

}  // namespace poleslam::test
