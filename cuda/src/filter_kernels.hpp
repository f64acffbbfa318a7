// cuda/src/filter_kernels.hpp: the kernels of the CUDA backend, behind plain launch functions
// so that the host class (particle_filter_cuda.cpp) is ordinary C++. Internal to cuda/.
//
// Every per-particle kernel is thin: index -> call the estimator's PS_HD function -> store,
// plus a block partial of the step's reductions. Each reduction kernel ends with the
// "last block done" pattern: blocks write fixed-size partials, take a ticket, and the block
// that takes the last ticket combines all partials in a fixed order (strided per thread, then a
// fixed shuffle tree). The combination order never depends on which block finished first, so
// results are bitwise identical from run to run on one GPU and build. Resampling works on the
// estimator's fixed-point weights (estimator/resample.hpp), whose sums are exact in any order, so
// it draws the CPU backend's ancestors bit for bit.
#pragma once

#include <cuda_runtime_api.h>

#include <cstdint>

#include "estimator/config.hpp"
#include "estimator/particle.hpp"
#include "estimator/resample.hpp"
#include "estimator/scan_context.hpp"
#include "estimator/types.hpp"

namespace poleslam::cuda_backend {

/// Threads per block of the per-particle kernels (and so particles per block partial and per
/// block of the scans).
constexpr int32_t kThreads = 256;
/// Threads per block of the staged update kernel (its particles in shared memory:
/// 64 x 740 B = 46 KiB, under the 48 KiB a block gets without opting in).
constexpr int32_t kStagedThreads = 64;

/// Weighted moments of the particle cloud about a reference pose (x_ref, y_ref, theta_ref).
/// With weights a_i and scale s (w_i = s a_i): W = sum a, W2 = sum a^2, first moments of
/// dx = x - x_ref, dy, dt_f = wrap_f(theta - ref) (float, as the CPU backend) and dt_d (the
/// same offset in double), and the second moments of (dx, dy, dt_d).
struct Moments {
  double v[12];
};
enum MomentIndex : int { kW = 0, kW2, kDx, kDy, kDtF, kDtD, kXx, kXy, kXt, kYy, kYt, kTt };

/// Block partial of the update kernel: max log weight with its (lowest) index and the map-full
/// counters.
struct MaxPartial {
  float max_lw;
  int32_t argmax;
  uint32_t drops;
  uint32_t evictions;
};

/// Block partial of the fixed-point weights: their sum (also the block's CDF total) and the sum
/// of their squares (Neff).
struct FixedPartial {
  uint64_t sum;
  estimator::U128 sum_sq;
};

/// Device-resident filter state shared by the kernels of a step.
struct DevState {
  double scale;          ///< w_i = e_i * scale (e = relative weights buffer)
  uint64_t total_fixed;  ///< Q: sum of the fixed-point weights of this update
  float max_lw;          ///< max log weight of this update
  int32_t best;          ///< most likely particle (before resampling)
  int32_t nonfinite;     ///< the max log weight was NaN/Inf: weights restart (CPU rule)
  int32_t resample;      ///< this update resamples
  int32_t best_moved;    ///< the resampling drew the best particle zero times (slot 0 reported)
  estimator::Pose2 best_pose;  ///< pose of the best particle after the latest step
  uint32_t tickets[4];         ///< last-block-done counters, one per reduction kernel
};

/// What a step sends back to the host in one small copy.
struct StepOut {
  estimator::Pose2 pose;  ///< weighted mean pose
  double cov[6];          ///< xx xy xt yy yt tt
  double neff;
  int32_t best;      ///< best particle before resampling
  int32_t new_best;  ///< after resampling: `best` if it kept its slot, else 0 (the CPU's rule)
  int32_t resampled;
  int32_t nonfinite;
  uint32_t drops;
  uint32_t evictions;
  int32_t landmark_count;
  estimator::MapLandmark map[estimator::kMaxLandmarks];
};

/// Device pointers of one filter (all allocated by init()).
struct DeviceBuffers {
  estimator::Particle* cur;  ///< the particles (resampling copies in place)
  double* e;                 ///< relative weights exp(log_w - max), m
  uint64_t* cdf_loc;         ///< fixed-point weights' inclusive prefix sums within each block, m
  uint64_t* cdf_off;         ///< exclusive prefix sums of the block totals, blocks
  int32_t* count;            ///< copies per particle of a resampling (0 between resamplings), m
  uint64_t* plan_loc;        ///< per block inclusive scans of (hole << 32 | extra copies), m
  uint64_t* plan_off;        ///< their exclusive block offsets, blocks
  int32_t* ancestor;         ///< source slot of every particle at the latest resampling, m
  Moments* moments;          ///< ceil(m / kThreads)
  FixedPartial* fixed;       ///< ceil(m / kThreads)
  MaxPartial* maxp;          ///< ceil(m / kStagedThreads) (the update kernel's blocks)
  DevState* state;
  StepOut* out;
  int32_t m;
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
/// then (gated on the device by Neff < ratio * m) resampling in place. Ends with the
/// device-to-host copy of StepOut into `host_out` (pinned); the caller synchronises. `marks`
/// (optional, 3 events): recorded after the update kernel, the weights kernel and resampling.
cudaError_t launch_update(const DeviceBuffers& b, const estimator::ScanContext& sc,
                          const estimator::UpdateParams& u, estimator::Mode mode,
                          double resample_ratio, uint64_t seed, uint64_t step, int32_t confirm_seen,
                          StepOut* host_out, cudaStream_t stream,
                          const cudaEvent_t* marks = nullptr);

}  // namespace poleslam::cuda_backend
