// cuda/src/filter_kernels.hpp: the kernels of the CUDA backend, behind plain launch functions
// so that the host class (particle_filter_cuda.cpp) is ordinary C++. Internal to cuda/.
//
// Every per-particle kernel is thin: index -> call the estimator's PS_HD function -> store,
// plus a block partial of the step's reductions. Each reduction kernel ends with the
// "last block done" pattern: blocks write fixed-size partials, take a ticket, and the block
// that takes the last ticket combines all partials in a fixed order (strided per thread, then a
// fixed shuffle tree). The combination order never depends on which block finished first, so
// results are bitwise identical from run to run on one GPU and build.
#pragma once

#include <cuda_runtime_api.h>

#include <cstdint>

#include "estimator/config.hpp"
#include "estimator/particle.hpp"
#include "estimator/scan_context.hpp"
#include "estimator/types.hpp"

namespace poleslam::cuda_backend {

/// Threads per block of the per-particle kernels (and so particles per block partial).
constexpr int32_t kThreads = 256;
/// Threads per block of the staged update kernel (its particles in shared memory:
/// 64 x 740 B = 46 KiB, under the 48 KiB a block gets without opting in).
constexpr int32_t kStagedThreads = 64;
/// Particles per block of the systematic CDF scan and leaves per block of the sum tree.
constexpr int32_t kScanBlock = 1024;

/// Weighted moments of the particle cloud about a reference pose (x_ref, y_ref, theta_ref).
/// With weights a_i and scale s (w_i = s a_i): W = sum a, W2 = sum a^2, first moments of
/// dx = x - x_ref, dy, dt_f = wrap_f(theta - ref) (float, as the CPU backend) and dt_d (the
/// same offset in double), and the second moments of (dx, dy, dt_d).
struct Moments {
  double v[12];
};
enum MomentIndex : int { kW = 0, kW2, kDx, kDy, kDtF, kDtD, kXx, kXy, kXt, kYy, kYt, kTt };

/// Block partial of the update kernel: max log weight with its (lowest) index, a non-finite
/// flag and the map-full counters.
struct MaxPartial {
  float max_lw;
  int32_t argmax;
  int32_t nonfinite;
  int32_t valid;
  uint32_t drops;
  uint32_t evictions;
};

/// Device-resident filter state shared by the kernels of a step.
struct DevState {
  double scale;                ///< w_i = e_i * scale (e = unnormalised weights buffer)
  float max_lw;                ///< max log weight of this update
  int32_t best;                ///< most likely particle (before resampling)
  int32_t nonfinite;           ///< a log weight was NaN/Inf: weights restart (CPU rule)
  int32_t resample;            ///< this update resamples
  estimator::Pose2 best_pose;  ///< pose of the best particle after the latest step
  uint32_t tickets[4];         ///< last-block-done counters, one per reduction kernel
};

/// What a step sends back to the host in one small copy.
struct StepOut {
  estimator::Pose2 pose;  ///< weighted mean pose
  double cov[6];          ///< xx xy xt yy yt tt
  double neff;
  int32_t best;      ///< best particle before resampling
  int32_t new_best;  ///< its first copy after resampling (atomicMin over outputs)
  int32_t resampled;
  int32_t nonfinite;
  uint32_t drops;
  uint32_t evictions;
  int32_t landmark_count;
  estimator::MapLandmark map[estimator::kMaxLandmarks];
  estimator::Pose2 best_pose;  ///< pose of `best` (the site map's merge reads it, bit for bit)
  estimator::ParticleUpdateStats best_stats;  ///< `best`'s update statistics (noise adaptation)
};

/// Device pointers of one filter (all allocated by init()).
struct DeviceBuffers {
  estimator::Particle* cur;
  estimator::Particle* spare;
  double* e;          ///< unnormalised weights (exp of relative log weight), m
  int32_t* idx;       ///< resampling sources, m
  double* cdf;        ///< systematic: per-block inclusive scans, m
  double* block_off;  ///< systematic: exclusive scan of the block totals, ceil(m / kScanBlock)
  double* tree;       ///< thesis: 2 n2 - 1 nodes (null in fastslam1)
  Moments* moments;   ///< ceil(m / kThreads)
  MaxPartial* maxp;   ///< ceil(m / kStagedThreads) (the update kernel's blocks)
  estimator::ParticleUpdateStats* pstats;  ///< per particle, of the latest update
  DevState* state;
  StepOut* out;
  int32_t m;
  int32_t n2;      ///< next_pow2(m) (thesis tree)
  int32_t staged;  ///< update kernel variant: 1 = particles staged in shared memory
};

// Each launch function enqueues its kernel(s) on `stream` and returns cudaGetLastError().

/// particle_init for every particle (key {seed, 0, i, kInit}), weights 1/m, estimate.
cudaError_t launch_init(const DeviceBuffers& b, const estimator::Pose2& start, float sigma_xy,
                        float sigma_theta, uint64_t seed, cudaStream_t stream);

/// particle_predict_wheels / particle_predict_twist (key {seed, step, i, kMotion}) fused with
/// the estimate; `best` is the host's current best particle index.
cudaError_t launch_predict_wheels(const DeviceBuffers& b, float left_rad, float right_rad,
                                  const estimator::RobotGeometry& g,
                                  const estimator::MotionNoise& noise, estimator::Mode mode,
                                  uint64_t seed, uint64_t step, int32_t best, cudaStream_t stream);
cudaError_t launch_predict_twist(const DeviceBuffers& b, float v_mps, float w_radps, float dt_s,
                                 const estimator::MotionNoise& noise, estimator::Mode mode,
                                 uint64_t seed, uint64_t step, int32_t best, cudaStream_t stream);

/// Asynchronous device-to-host copy of StepOut into `host_out` (pinned).
cudaError_t launch_copy_out(const DeviceBuffers& b, StepOut* host_out, cudaStream_t stream);

/// The measurement update of a step: per-particle update, weights + Neff + estimate + map,
/// then (gated on the device by Neff < ratio * m) resampling into b.spare. Ends with the
/// device-to-host copy of StepOut into `host_out` (pinned); the caller synchronises.
cudaError_t launch_update(const DeviceBuffers& b, const estimator::ScanContext& sc,
                          const estimator::UpdateParams& u, estimator::Mode mode,
                          double resample_ratio, uint64_t seed, uint64_t step, double u0,
                          int32_t confirm_seen, StepOut* host_out, cudaStream_t stream);

}  // namespace poleslam::cuda_backend
