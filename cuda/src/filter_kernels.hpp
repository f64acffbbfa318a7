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

/// 32-bit words of an estimator::Particle: the device stores particles as one array per word.
static_assert(sizeof(estimator::Particle) % 4 == 0, "particles are stored as 32-bit words");
constexpr int kParticleWords = static_cast<int>(sizeof(estimator::Particle) / 4);

/// Threads per block of the per-particle kernels (and so particles per block partial and per
/// block of the scans).
constexpr int32_t kThreads = 256;
/// Threads per block of the staged update kernel (its particles in shared memory: 64 x 820 B =
/// 52 KiB, above the 48 KiB a block gets without opting in: prepare_kernels()), and the most a
/// variant may use (POLESLAM_CUDA_UPDATE=staged32 | staged128).
constexpr int32_t kStagedThreads = 64;
constexpr int32_t kMaxStagedThreads = 128;
/// The smallest block of any update variant (sizes the update's block partials).
constexpr int32_t kMinUpdateThreads = 32;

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
  uint32_t recalls;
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
  int32_t ref_index;     ///< the estimate's best particle (the motion estimate's reference)
  estimator::Pose2 best_pose;  ///< pose of the best particle after the latest step
  uint32_t tickets[4];         ///< last-block-done counters, one per reduction kernel
  int32_t cur;                 ///< the store (0 or 1) that holds the particles
  /// A gather resampling is pending (0: none): particle i is slot ancestor[i] of store `cur`
  /// with log weight 0 (1), or the same with its pose already moved to slot i of the other store
  /// by the motions since (2), until the next update writes it into the other store.
  int32_t gather;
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
  uint32_t recalls;  ///< site landmarks restored into particles (all particles)
  int32_t landmark_count;
  estimator::MapLandmark map[estimator::kMaxLandmarks];
  estimator::Pose2 best_pose;  ///< pose of `best` (the site map's merge reads it, bit for bit)
  estimator::ParticleUpdateStats best_stats;  ///< `best`'s update statistics (noise adaptation)
};

/// Motion inputs a step may carry before its update (predict() calls waiting for the next step).
constexpr int32_t kMaxPendingMotions = 16;

/// One motion input: wheels (a = left, b = right) or twist (a = v, b = omega, c = dt), with the
/// RNG step it was given at predict() and its noise (odometry calibration widens the proportional
/// terms while it is uncertain: OdometryCalibrator::with_uncertainty, so it changes per input).
/// FastSLAM 2.0 moves without noise; `diffuse` then spreads every particle after this motion by
/// the motion covariance q (MotionCovariance::prior_too_long), as the CPU backend does.
struct MotionIn {
  int32_t twist;
  float a, b, c;
  uint64_t step;
  estimator::MotionNoise noise;
  int32_t diffuse;
  float q[6];
};

/// What a step sends to the device in one small copy (from a pinned host buffer). A motion-only
/// step copies only the part before `sc`.
struct StepIn {
  int32_t n_motion;      ///< motions to apply, in order, before the update (0..kMaxPendingMotions)
  uint32_t sys_hi;       ///< systematic resampling's random words (the CPU backend's key
  uint32_t sys_lo;       ///< {seed, update_step, 0, kResample}, block 0, words 0 and 1)
  uint64_t update_step;  ///< RNG step of the update
  float sigma_range_m;   ///< the update's measurement sigmas (noise adaptation: these change)
  float sigma_range_rel;
  float sigma_bearing_rad;
  MotionIn motion[kMaxPendingMotions];
  estimator::ScanContext sc;
};

/// Device pointers of one filter (all allocated by init()).
///
/// The particles are a struct of arrays by 32-bit word of estimator::Particle: word w of particle
/// i is words[w * pitch + i], pitch = m rounded up to 32 (128-byte rows). So every access a warp
/// makes to one field of its 32 particles is one coalesced 128-byte transaction (a particle-major
/// record is 820 bytes: the same field of 32 particles lies in 32 cache lines), kernels that need
/// only the pose and weight read 16 bytes per particle, and thesis mode skips the 80 words it
/// never uses.
///
/// Two stores: resampling (gather mode, the default) only records each slot's ancestor, and the
/// next step's update reads slot i's words from the ancestor's slot in the current store and
/// writes them to slot i of the other one, which then becomes current (DevState::cur, gather).
/// The update reads and writes every particle anyway, so a resampling costs no copy. Copy mode
/// (POLESLAM_CUDA_RESAMPLE=copy, for comparison) copies into the empty slots in place, as the
/// CPU backend does, and uses one store.
struct DeviceBuffers {
  uint32_t* words[2];  ///< the particle stores, kParticleWords x pitch each
  int64_t pitch;
  double* e;            ///< relative weights exp(log_w - max), m
  uint64_t* cdf_loc;    ///< fixed-point weights' inclusive prefix sums within each block, m
  uint64_t* cdf_off;    ///< exclusive prefix sums of the block totals, blocks
  int32_t* count;       ///< copies per particle of a resampling (0 between resamplings), m
  uint64_t* plan_loc;   ///< per block inclusive scans of (hole << 32 | extra copies), m
  uint64_t* plan_off;   ///< their exclusive block offsets, blocks
  int32_t* ancestor;    ///< source slot of every particle at the latest resampling, m
  Moments* moments;     ///< ceil(m / kThreads)
  FixedPartial* fixed;  ///< ceil(m / kThreads)
  MaxPartial* maxp;     ///< ceil(m / kMinUpdateThreads) (the update kernel's blocks, at most)
  estimator::ParticleUpdateStats* pstats;  ///< per particle, of the latest update
  DevState* state;
  StepOut* out;
  StepIn* in;
  int32_t m;
  /// Update kernel variant: 0 = particles staged in shared memory (staged_threads per block),
  /// else each thread works on its particle in global memory, this many threads per block.
  int32_t update_threads;
  int32_t staged_threads;  ///< 32, kStagedThreads (default) or kMaxStagedThreads
  /// 1: resampling gathers (the next update reads the ancestors); 0: it copies in place.
  int32_t gather_resample;
  /// 1: the fastslam updates use estimator::LeanPairTable (the default); 0: PairTable, as the
  /// CPU (POLESLAM_CUDA_PAIRS=batch, for comparison). The same bits either way.
  int32_t lean_pairs;
  /// The staged fastslam updates' record: 1 estimator::SplitParticle (the default), 0 the whole
  /// Particle (POLESLAM_CUDA_STAGE=full), 2 estimator::MeansParticle (=means, with the lean
  /// table only); for comparison. The same bits in each.
  int32_t stage_record;
};

/// Everything a step's kernels take that does not change after init().
struct StepStatic {
  estimator::Mode mode;
  estimator::RobotGeometry geometry;
  estimator::UpdateParams params;
  double resample_ratio;  ///< resample when Neff < ratio * m
  int32_t confirm_seen;
  uint64_t seed;
};

/// The first `count` particles as estimator::Particle records into device memory `out`
/// (downloads).
cudaError_t enqueue_records(const DeviceBuffers& b, estimator::Particle* out, int32_t count,
                            cudaStream_t stream);

/// particle_init for every particle (key {seed, 0, i, kInit}), weights 1/m, estimate, then the
/// device-to-host copy of StepOut into `host_out` (pinned). Plain launches (init and reset only).
cudaError_t enqueue_init(const DeviceBuffers& b, const estimator::Pose2& start, float sigma_xy,
                         float sigma_theta, uint64_t seed, StepOut* host_out, cudaStream_t stream);

/// Kernel attributes set once before any launch (the staged update kernel's shared memory).
/// carveout_percent: the update kernels' preferred shared-memory carveout (0..100 % of the
/// unified L1/shared SRAM), or -1 to leave it to the driver.
cudaError_t prepare_kernels(int32_t carveout_percent);

/// One step, on `stream` (the host captures it into a CUDA graph once and replays it): copy of
/// *host_in to the device, the pending motions (`predict`: keys {seed, motion step, i, kMotion};
/// with the motion estimate unless `update` follows), the update (`update`: per-particle update,
/// weights, Neff, estimate, map, and resampling in place when the device decides it), copy of
/// StepOut to *host_out. `marks` (optional, 5 events): recorded at the start and after the
/// motions, the update kernel, the weights and resampling.
cudaError_t enqueue_step(const DeviceBuffers& b, const StepStatic& st, bool predict, bool update,
                         const StepIn* host_in, StepOut* host_out, cudaStream_t stream,
                         const cudaEvent_t* marks);

}  // namespace poleslam::cuda_backend
