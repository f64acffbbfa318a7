// cuda/src/filter_kernels.cu: kernels of the CUDA backend (see filter_kernels.hpp).
//
// Kernels per step (docs/cuda_backend.md):
//   predict: k_predict (motion + estimate, one launch)
//   update:  k_update (association/EKF/weight + max) -> k_weights (exp, Neff, estimate, map,
//            resampling decision) -> k_cdf | k_tree -> k_search_* -> k_gather (the last three
//            return at once unless the device decided to resample) -> one D2H copy.
#include <cuda_runtime.h>

#include <climits>
#include <cstddef>

#include "estimator/particle_steps.hpp"
#include "estimator/resample.hpp"
#include "filter_kernels.hpp"

namespace poleslam::cuda_backend {
namespace {

using estimator::Mode;
using estimator::Particle;
using estimator::Pose2;
using estimator::RngKey;
using estimator::RngStream;

constexpr unsigned kFull = 0xffffffffu;
constexpr int kTicketPredict = 0;
constexpr int kTicketUpdate = 1;
constexpr int kTicketWeights = 2;
constexpr int kTicketResample = 3;

static_assert(sizeof(Particle) % 4 == 0, "particles are copied as 32-bit words");
constexpr int kParticleWords = static_cast<int>(sizeof(Particle) / 4);
constexpr int kLogWWord = static_cast<int>(offsetof(Particle, log_w) / 4);

// ---------------------------------------------------------------------------------------------
// Deterministic block reductions (fixed shuffle trees; blockDim.x is a multiple of 32)
// ---------------------------------------------------------------------------------------------

template <int kN>
__device__ void block_sum(double (&v)[kN], double (*sh)[kN]) {
  for (int off = 16; off > 0; off >>= 1) {
    for (int k = 0; k < kN; ++k) v[k] += __shfl_down_sync(kFull, v[k], off);
  }
  const int lane = threadIdx.x & 31;
  const int warp = threadIdx.x >> 5;
  if (lane == 0) {
    for (int k = 0; k < kN; ++k) sh[warp][k] = v[k];
  }
  __syncthreads();
  if (warp == 0) {
    const int nw = static_cast<int>(blockDim.x >> 5);
    for (int k = 0; k < kN; ++k) v[k] = lane < nw ? sh[lane][k] : 0.0;
    for (int off = 16; off > 0; off >>= 1) {
      for (int k = 0; k < kN; ++k) v[k] += __shfl_down_sync(kFull, v[k], off);
    }
  }
  __syncthreads();  // sh may be reused
}

/// Thread 0 has written this block's partial; returns (block-uniformly) whether this block is
/// the last to finish. Only which block combines depends on timing, never the combining order.
__device__ bool last_block_done(unsigned int* ticket) {
  __shared__ bool last;
  if (threadIdx.x == 0) {
    __threadfence();
    const unsigned int t = atomicAdd(ticket, 1u);
    last = (t == gridDim.x - 1);
  }
  __syncthreads();
  return last;
}

/// Block sum of the moments, partial per block, and in the last block the total over blocks
/// (each thread sums blocks t, t + T, ... in order, then the fixed tree). @return true in
/// thread 0 of the last block, whose v then holds the total.
__device__ bool reduce_moments(double (&v)[12], Moments* part, unsigned int* ticket) {
  __shared__ double sh[32][12];
  block_sum<12>(v, sh);
  if (threadIdx.x == 0) {
    for (int k = 0; k < 12; ++k) part[blockIdx.x].v[k] = v[k];
  }
  if (!last_block_done(ticket)) return false;
  for (int k = 0; k < 12; ++k) v[k] = 0.0;
  for (unsigned int b = threadIdx.x; b < gridDim.x; b += blockDim.x) {
    for (int k = 0; k < 12; ++k) v[k] += __ldcg(&part[b].v[k]);
  }
  block_sum<12>(v, sh);
  if (threadIdx.x == 0) *ticket = 0u;  // ready for the next launch (stream-ordered)
  return threadIdx.x == 0;
}

/// Weighted moments of one particle about the reference pose (see Moments).
__device__ __forceinline__ void accumulate(double (&v)[12], double a, const Pose2& p,
                                           const Pose2& ref) {
  const double dx = static_cast<double>(p.x_m) - static_cast<double>(ref.x_m);
  const double dy = static_cast<double>(p.y_m) - static_cast<double>(ref.y_m);
  const float dtf = estimator::wrap_angle(p.theta_rad - ref.theta_rad);
  const double dtd =
      estimator::wrap_angle(static_cast<double>(p.theta_rad) - static_cast<double>(ref.theta_rad));
  v[kW] = a;
  v[kW2] = a * a;
  v[kDx] = a * dx;
  v[kDy] = a * dy;
  v[kDtF] = a * static_cast<double>(dtf);
  v[kDtD] = a * dtd;
  v[kXx] = a * dx * dx;
  v[kXy] = a * dx * dy;
  v[kXt] = a * dx * dtd;
  v[kYy] = a * dy * dy;
  v[kYt] = a * dy * dtd;
  v[kTt] = a * dtd * dtd;
}

/// Mean pose and covariance from the total moments with weights w = s a. The heading mean is
/// ref + sum w wrap(theta - ref) (the CPU backend's rule); the covariance is
/// sum w (u - U)(v - V) = S_uv - V D_u - U D_v + U V W, with D the first moments about ref and
/// U, V the mean offsets, so no second pass over the particles is needed.
__device__ void finalize_pose(const double (&v)[12], double s, const Pose2& ref, StepOut* out) {
  const double w = s * v[kW];
  const double dx = s * v[kDx];
  const double dy = s * v[kDy];
  const double dm = s * v[kDtF];  // mean heading offset (as the CPU computes it)
  const double dd = s * v[kDtD];
  const double mean_theta = estimator::wrap_angle(static_cast<double>(ref.theta_rad) + dm);
  out->pose.x_m = static_cast<float>(static_cast<double>(ref.x_m) + dx);
  out->pose.y_m = static_cast<float>(static_cast<double>(ref.y_m) + dy);
  out->pose.theta_rad = static_cast<float>(mean_theta);
  out->cov[0] = s * v[kXx] - 2.0 * dx * dx + dx * dx * w;
  out->cov[1] = s * v[kXy] - 2.0 * dx * dy + dx * dy * w;
  out->cov[2] = s * v[kXt] - dm * dx - dx * dd + dx * dm * w;
  out->cov[3] = s * v[kYy] - 2.0 * dy * dy + dy * dy * w;
  out->cov[4] = s * v[kYt] - dm * dy - dy * dd + dy * dm * w;
  out->cov[5] = s * v[kTt] - 2.0 * dm * dd + dm * dm * w;
}

// ---------------------------------------------------------------------------------------------
// Init and predict
// ---------------------------------------------------------------------------------------------

struct MotionInput {
  int32_t twist;  ///< 0: wheels (a = left, b = right); 1: twist (a = v, b = omega, c = dt)
  float a, b, c;
};

__device__ __forceinline__ void apply_motion(Particle* p, const MotionInput& in,
                                             const estimator::RobotGeometry& g,
                                             const estimator::MotionNoise& noise, Mode mode,
                                             const RngKey& key) {
  if (in.twist) {
    estimator::particle_predict_twist(p, in.a, in.b, in.c, noise, mode, key);
  } else {
    estimator::particle_predict_wheels(p, in.a, in.b, g, noise, mode, key);
  }
}

__global__ void __launch_bounds__(kThreads)
    k_init(DeviceBuffers b, Pose2 start, float sigma_xy, float sigma_th, uint64_t seed) {
  // The reference heading of the estimate is particle 0's: thread 0 of every block computes it
  // with the same function and key, so no block waits for another.
  __shared__ alignas(Particle) unsigned char tmp_raw[sizeof(Particle)];
  Particle* tmp = reinterpret_cast<Particle*>(tmp_raw);
  if (threadIdx.x == 0) {
    estimator::particle_init(tmp, start, sigma_xy, sigma_th, RngKey{seed, 0, 0u, RngStream::kInit});
  }
  __syncthreads();
  const Pose2 ref = tmp->pose;
  const int32_t i = static_cast<int32_t>(blockIdx.x * blockDim.x + threadIdx.x);
  const double w0 = 1.0 / static_cast<double>(b.m);
  double v[12] = {};
  if (i < b.m) {
    Particle* p = &b.cur[i];
    estimator::particle_init(p, start, sigma_xy, sigma_th,
                             RngKey{seed, 0, static_cast<uint32_t>(i), RngStream::kInit});
    b.e[i] = 1.0;
    accumulate(v, w0, p->pose, ref);
  }
  if (reduce_moments(v, b.moments, &b.state->tickets[kTicketPredict])) {
    finalize_pose(v, 1.0, ref, b.out);
    b.out->neff = static_cast<double>(b.m);
    b.out->best = 0;
    b.out->new_best = 0;
    b.out->resampled = 0;
    b.out->nonfinite = 0;
    b.out->drops = 0;
    b.out->evictions = 0;
    b.out->landmark_count = 0;
    b.state->scale = w0;
    b.state->best = 0;
    b.state->best_pose = ref;
    b.state->resample = 0;
    b.state->nonfinite = 0;
  }
}

__global__ void __launch_bounds__(kThreads)
    k_predict(DeviceBuffers b, MotionInput in, estimator::RobotGeometry g,
              estimator::MotionNoise noise, Mode mode, uint64_t seed, uint64_t step, int32_t best) {
  // Reference = the best particle's pose after this motion, recomputed per block from its
  // pose before the motion (kept in DevState) with the same function and key.
  __shared__ alignas(Particle) unsigned char tmp_raw[sizeof(Particle)];
  Particle* tmp = reinterpret_cast<Particle*>(tmp_raw);
  if (threadIdx.x == 0) {
    tmp->pose = b.state->best_pose;
    apply_motion(tmp, in, g, noise, mode,
                 RngKey{seed, step, static_cast<uint32_t>(best), RngStream::kMotion});
  }
  __syncthreads();
  const Pose2 ref = tmp->pose;
  const double s = b.state->scale;
  const int32_t i = static_cast<int32_t>(blockIdx.x * blockDim.x + threadIdx.x);
  double v[12] = {};
  if (i < b.m) {
    Particle* p = &b.cur[i];
    apply_motion(p, in, g, noise, mode,
                 RngKey{seed, step, static_cast<uint32_t>(i), RngStream::kMotion});
    accumulate(v, b.e[i] * s, p->pose, ref);
  }
  if (reduce_moments(v, b.moments, &b.state->tickets[kTicketPredict])) {
    finalize_pose(v, 1.0, ref, b.out);
    b.state->best_pose = ref;
  }
}

// ---------------------------------------------------------------------------------------------
// Measurement update
// ---------------------------------------------------------------------------------------------

struct MaxItem {
  float v;
  int32_t idx;
  int32_t nonfinite;
  int32_t valid;
  uint32_t drops;
  uint32_t evictions;
};

/// Max log weight, lowest index on ties: commutative and associative, so the result equals the
/// CPU backend's first-maximum scan for any combining order.
__device__ __forceinline__ MaxItem combine(const MaxItem& a, const MaxItem& b) {
  const bool take_b = b.valid && (!a.valid || b.v > a.v || (b.v == a.v && b.idx < a.idx));
  MaxItem r = take_b ? b : a;
  r.valid = a.valid | b.valid;
  r.nonfinite = a.nonfinite | b.nonfinite;
  r.drops = a.drops + b.drops;
  r.evictions = a.evictions + b.evictions;
  return r;
}

__device__ __forceinline__ MaxItem shfl_down(const MaxItem& x, int off) {
  MaxItem r;
  r.v = __shfl_down_sync(kFull, x.v, off);
  r.idx = __shfl_down_sync(kFull, x.idx, off);
  r.nonfinite = __shfl_down_sync(kFull, x.nonfinite, off);
  r.valid = __shfl_down_sync(kFull, x.valid, off);
  r.drops = __shfl_down_sync(kFull, x.drops, off);
  r.evictions = __shfl_down_sync(kFull, x.evictions, off);
  return r;
}

__device__ MaxItem block_max(MaxItem x) {
  __shared__ MaxItem sh[32];
  for (int off = 16; off > 0; off >>= 1) x = combine(x, shfl_down(x, off));
  const int lane = threadIdx.x & 31;
  const int warp = threadIdx.x >> 5;
  if (lane == 0) sh[warp] = x;
  __syncthreads();
  if (warp == 0) {
    const int nw = static_cast<int>(blockDim.x >> 5);
    x = lane < nw ? sh[lane] : MaxItem{0.0f, INT_MAX, 0, 0, 0u, 0u};
    for (int off = 16; off > 0; off >>= 1) x = combine(x, shfl_down(x, off));
  }
  __syncthreads();
  return x;
}

/// kStaged: the block's particles are copied into shared memory with coalesced 32-bit loads,
/// updated there (the per-particle function only sees a Particle*), and copied back. Without
/// it each thread works on its 740-byte particle in global memory, so a warp's accesses touch
/// 32 cache lines 740 bytes apart.
template <Mode kMode, bool kStaged>
__global__ void __launch_bounds__(kThreads)
    k_update(DeviceBuffers b, const __grid_constant__ estimator::ScanContext sc,
             const __grid_constant__ estimator::UpdateParams u) {
  extern __shared__ uint32_t stage[];
  const int32_t first = static_cast<int32_t>(blockIdx.x * blockDim.x);
  const int32_t i = first + static_cast<int32_t>(threadIdx.x);
  const int32_t in_block = min(static_cast<int32_t>(blockDim.x), b.m - first);
  uint32_t* gwords = reinterpret_cast<uint32_t*>(b.cur + first);
  Particle* p = &b.cur[i];
  if (kStaged) {
    for (int32_t w = threadIdx.x; w < in_block * kParticleWords; w += blockDim.x) {
      stage[w] = gwords[w];
    }
    __syncthreads();
    p = reinterpret_cast<Particle*>(stage) + threadIdx.x;
  }
  MaxItem it{0.0f, INT_MAX, 0, 0, 0u, 0u};
  if (i < b.m) {
    estimator::ParticleUpdateStats ps{};
    if (kMode == Mode::kThesis) {
      estimator::thesis_update_particle(p, sc, u, &ps);
    } else {
      estimator::fastslam1_update_particle(p, sc, u, &ps);
    }
    const float lw = p->log_w;
    b.pstats[i] = ps;
    it = MaxItem{lw, i, isfinite(lw) ? 0 : 1, 1, ps.map_full_drops, ps.map_full_evictions};
  }
  if (kStaged) {
    __syncthreads();
    for (int32_t w = threadIdx.x; w < in_block * kParticleWords; w += blockDim.x) {
      gwords[w] = stage[w];
    }
  }
  it = block_max(it);
  if (threadIdx.x == 0) {
    b.maxp[blockIdx.x] = MaxPartial{it.v, it.idx, it.nonfinite, it.valid, it.drops, it.evictions};
  }
  unsigned int* ticket = &b.state->tickets[kTicketUpdate];
  if (!last_block_done(ticket)) return;
  MaxItem acc{0.0f, INT_MAX, 0, 0, 0u, 0u};
  for (unsigned int k = threadIdx.x; k < gridDim.x; k += blockDim.x) {
    const MaxPartial* q = &b.maxp[k];
    const MaxItem x{__ldcg(&q->max_lw), __ldcg(&q->argmax), __ldcg(&q->nonfinite),
                    __ldcg(&q->valid),  __ldcg(&q->drops),  __ldcg(&q->evictions)};
    acc = combine(acc, x);
  }
  acc = block_max(acc);
  if (threadIdx.x == 0) {
    *ticket = 0u;
    // Non-finite log weight: the CPU backend restarts the weights (max 0, best 0).
    const bool bad = acc.nonfinite != 0 || !isfinite(acc.v);
    b.state->nonfinite = bad ? 1 : 0;
    b.state->max_lw = bad ? 0.0f : acc.v;
    b.state->best = bad ? 0 : acc.idx;
    b.out->drops = acc.drops;
    b.out->evictions = acc.evictions;
  }
}

__global__ void __launch_bounds__(kThreads)
    k_weights(DeviceBuffers b, double resample_ratio, int32_t confirm_seen) {
  const bool restart = b.state->nonfinite != 0;
  const float max_lw = b.state->max_lw;
  const int32_t best = b.state->best;
  const Pose2 ref = b.cur[best].pose;  // poses do not change in this kernel
  const int32_t i = static_cast<int32_t>(blockIdx.x * blockDim.x + threadIdx.x);
  double v[12] = {};
  if (i < b.m) {
    Particle* p = &b.cur[i];
    // Log weights stay relative to the best particle so they never drift out of range.
    const float lw = (restart ? 0.0f : p->log_w) - max_lw;
    p->log_w = lw;
    const double e = exp(static_cast<double>(lw));
    b.e[i] = e;
    accumulate(v, e, p->pose, ref);
  }
  if (!reduce_moments(v, b.moments, &b.state->tickets[kTicketWeights])) return;
  const double s = 1.0 / v[kW];
  const double neff = 1.0 / (v[kW2] * s * s);
  StepOut* out = b.out;
  finalize_pose(v, s, ref, out);
  out->neff = neff;
  out->best = best;
  out->new_best = b.m;
  out->nonfinite = restart ? 1 : 0;
  const int32_t rs = neff < resample_ratio * static_cast<double>(b.m) ? 1 : 0;
  out->resampled = rs;
  // The best particle's confirmed landmarks are the published map.
  out->landmark_count = estimator::particle_confirmed_map(b.cur[best], confirm_seen, out->map);
  out->best_pose = ref;
  out->best_stats = b.pstats[best];
  b.state->scale = s;
  b.state->best_pose = ref;
  b.state->resample = rs;
}

// ---------------------------------------------------------------------------------------------
// Resampling (every kernel returns at once unless k_weights decided to resample)
// ---------------------------------------------------------------------------------------------

/// Inclusive scan over a block of 1024 threads in a fixed order (warp shuffles, then the
/// warp totals by warp 0).
__device__ double block_inclusive_scan(double x, double* warp_tot) {
  const int lane = threadIdx.x & 31;
  const int warp = threadIdx.x >> 5;
  for (int off = 1; off < 32; off <<= 1) {
    const double y = __shfl_up_sync(kFull, x, off);
    if (lane >= off) x += y;
  }
  if (lane == 31) warp_tot[warp] = x;
  __syncthreads();
  if (warp == 0) {
    const int nw = static_cast<int>(blockDim.x >> 5);
    double t = lane < nw ? warp_tot[lane] : 0.0;
    for (int off = 1; off < 32; off <<= 1) {
      const double y = __shfl_up_sync(kFull, t, off);
      if (lane >= off) t += y;
    }
    warp_tot[lane] = t;  // inclusive scan of the warp totals
  }
  __syncthreads();
  if (warp > 0) x += warp_tot[warp - 1];
  __syncthreads();  // warp_tot may be reused
  return x;
}

/// Systematic resampling, part 1: the CDF of the normalised weights as per-block inclusive
/// scans plus an exclusive scan of the block totals (computed by the last block).
__global__ void __launch_bounds__(kScanBlock) k_cdf(DeviceBuffers b) {
  if (!b.state->resample) return;
  __shared__ double warp_tot[32];
  __shared__ double incl_sh[kScanBlock];
  __shared__ double carry;
  const double s = b.state->scale;
  const int32_t i = static_cast<int32_t>(blockIdx.x * blockDim.x + threadIdx.x);
  const double w = i < b.m ? b.e[i] * s : 0.0;
  const double c = block_inclusive_scan(w, warp_tot);
  if (i < b.m) b.cdf[i] = c;
  if (threadIdx.x == blockDim.x - 1) {
    b.block_off[blockIdx.x] = c;  // the block total, turned into an offset by the last block
    __threadfence();              // visible device-wide before thread 0 takes the ticket
  }
  __syncthreads();
  unsigned int* ticket = &b.state->tickets[kTicketResample];
  if (!last_block_done(ticket)) return;
  // Totals -> exclusive offsets, in chunks of blockDim.x with a carry.
  if (threadIdx.x == 0) carry = 0.0;
  __syncthreads();
  const unsigned int nb = gridDim.x;
  for (unsigned int base = 0; base < nb; base += blockDim.x) {
    const unsigned int k = base + threadIdx.x;
    const double tot = k < nb ? __ldcg(&b.block_off[k]) : 0.0;
    const double incl = block_inclusive_scan(tot, warp_tot);
    incl_sh[threadIdx.x] = incl;
    const double c0 = carry;
    __syncthreads();
    // Exclusive = the left neighbour's inclusive value (no subtraction: exact and monotone).
    if (k < nb) b.block_off[k] = threadIdx.x == 0 ? c0 : c0 + incl_sh[threadIdx.x - 1];
    if (threadIdx.x == blockDim.x - 1) carry = c0 + incl;
    __syncthreads();
  }
  if (threadIdx.x == 0) *ticket = 0u;
}

/// Systematic resampling, part 2: output i takes the first source whose CDF exceeds
/// (i + u0) / m (the CPU backend's rule, the last particle if none does).
__global__ void __launch_bounds__(kThreads) k_search_systematic(DeviceBuffers b, double u0) {
  if (!b.state->resample) return;
  const int32_t i = static_cast<int32_t>(blockIdx.x * blockDim.x + threadIdx.x);
  if (i >= b.m) return;
  const double pos = (static_cast<double>(i) + u0) * (1.0 / static_cast<double>(b.m));
  int32_t lo = 0;
  int32_t hi = b.m - 1;
  while (lo < hi) {
    const int32_t mid = (lo + hi) >> 1;
    const double c = b.cdf[mid] + b.block_off[mid / kScanBlock];
    if (c > pos) {
      hi = mid;
    } else {
      lo = mid + 1;
    }
  }
  b.idx[i] = lo;
  if (lo == b.state->best) atomicMin(&b.out->new_best, i);
}

/// Thesis resampling, part 1: the binary sum tree (build_sum_tree's layout and summation
/// order, so the nodes equal the CPU backend's bit for bit given equal weights). Each block
/// builds the subtree over its blockDim.x leaves in shared memory; the last block builds the
/// levels above the block roots.
__global__ void __launch_bounds__(kScanBlock) k_tree(DeviceBuffers b, int32_t log2_n2) {
  if (!b.state->resample) return;
  __shared__ double sh[kScanBlock];
  const double s = b.state->scale;
  const int32_t leaves = static_cast<int32_t>(blockDim.x);
  const int32_t t = static_cast<int32_t>(threadIdx.x);
  const int32_t leaf = static_cast<int32_t>(blockIdx.x) * leaves + t;
  const double w = leaf < b.m ? b.e[leaf] * s : 0.0;
  b.tree[b.n2 - 1 + leaf] = w;
  sh[t] = w;
  __syncthreads();
  int32_t h = 1;
  for (int32_t cnt = leaves >> 1; cnt >= 1; cnt >>= 1, ++h) {
    double v = 0.0;
    if (t < cnt) v = sh[2 * t] + sh[2 * t + 1];
    __syncthreads();
    if (t < cnt) {
      sh[t] = v;
      const int32_t pos = static_cast<int32_t>(blockIdx.x) * cnt + t;
      b.tree[(1 << (log2_n2 - h)) - 1 + pos] = v;
    }
    __syncthreads();
  }
  unsigned int* ticket = &b.state->tickets[kTicketResample];
  if (!last_block_done(ticket)) return;
  for (; h <= log2_n2; ++h) {
    const int32_t cnt = b.n2 >> h;
    const int32_t first = (1 << (log2_n2 - h)) - 1;
    const int32_t child = (1 << (log2_n2 - h + 1)) - 1;
    for (int32_t k = t; k < cnt; k += leaves) {
      b.tree[first + k] = __ldcg(&b.tree[child + 2 * k]) + __ldcg(&b.tree[child + 2 * k + 1]);
    }
    __threadfence_block();
    __syncthreads();
  }
  if (threadIdx.x == 0) *ticket = 0u;
}

/// Thesis resampling, part 2: one uniform per output (key {seed, step, i, kResample}) searched
/// in the tree with the estimator's sum_tree_search.
__global__ void __launch_bounds__(kThreads)
    k_search_tree(DeviceBuffers b, uint64_t seed, uint64_t step) {
  if (!b.state->resample) return;
  const int32_t i = static_cast<int32_t>(blockIdx.x * blockDim.x + threadIdx.x);
  if (i >= b.m) return;
  const RngKey key{seed, step, static_cast<uint32_t>(i), RngStream::kResample};
  const r123::Philox4x32::ctr_type r = estimator::rng_block(key, 0);
  int32_t idx = estimator::sum_tree_search(b.tree, b.n2, estimator::u64_to_unit(r.v[0], r.v[1]));
  idx = idx < b.m ? idx : b.m - 1;
  b.idx[i] = idx;
  if (idx == b.state->best) atomicMin(&b.out->new_best, i);
}

/// Resampling, part 3: spare[i] = cur[idx[i]] with log weight 0 and weight 1/m; one warp per
/// particle so the 32-bit words of a particle are read and written coalesced.
__global__ void __launch_bounds__(kThreads) k_gather(DeviceBuffers b) {
  if (!b.state->resample) return;
  const int64_t g = static_cast<int64_t>(blockIdx.x) * blockDim.x + threadIdx.x;
  if (g == 0) b.state->scale = 1.0 / static_cast<double>(b.m);
  const int64_t pi = g >> 5;
  const int lane = static_cast<int>(g & 31);
  if (pi >= b.m) return;
  const uint32_t* src = reinterpret_cast<const uint32_t*>(&b.cur[b.idx[pi]]);
  uint32_t* dst = reinterpret_cast<uint32_t*>(&b.spare[pi]);
  for (int w = lane; w < kParticleWords; w += 32) dst[w] = w == kLogWWord ? 0u : src[w];
  if (lane == 0) b.e[pi] = 1.0;
  // Multinomial draws may miss the best particle; the host then takes particle 0 as the best,
  // and the next estimate's reference pose must be that particle's.
  if (pi == 0 && lane == 0 && b.out->new_best >= b.m) b.state->best_pose = b.cur[b.idx[0]].pose;
}

inline unsigned int blocks_for(int64_t items, int64_t per_block) {
  return static_cast<unsigned int>((items + per_block - 1) / per_block);
}

}  // namespace

cudaError_t launch_init(const DeviceBuffers& b, const Pose2& start, float sigma_xy,
                        float sigma_theta, uint64_t seed, cudaStream_t stream) {
  k_init<<<blocks_for(b.m, kThreads), kThreads, 0, stream>>>(b, start, sigma_xy, sigma_theta, seed);
  return cudaGetLastError();
}

cudaError_t launch_predict_wheels(const DeviceBuffers& b, float left_rad, float right_rad,
                                  const estimator::RobotGeometry& g,
                                  const estimator::MotionNoise& noise, Mode mode, uint64_t seed,
                                  uint64_t step, int32_t best, cudaStream_t stream) {
  const MotionInput in{0, left_rad, right_rad, 0.0f};
  k_predict<<<blocks_for(b.m, kThreads), kThreads, 0, stream>>>(b, in, g, noise, mode, seed, step,
                                                                best);
  return cudaGetLastError();
}

cudaError_t launch_predict_twist(const DeviceBuffers& b, float v_mps, float w_radps, float dt_s,
                                 const estimator::MotionNoise& noise, Mode mode, uint64_t seed,
                                 uint64_t step, int32_t best, cudaStream_t stream) {
  const MotionInput in{1, v_mps, w_radps, dt_s};
  k_predict<<<blocks_for(b.m, kThreads), kThreads, 0, stream>>>(b, in, estimator::RobotGeometry{},
                                                                noise, mode, seed, step, best);
  return cudaGetLastError();
}

cudaError_t launch_copy_out(const DeviceBuffers& b, StepOut* host_out, cudaStream_t stream) {
  return cudaMemcpyAsync(host_out, b.out, sizeof(StepOut), cudaMemcpyDeviceToHost, stream);
}

cudaError_t launch_update(const DeviceBuffers& b, const estimator::ScanContext& sc,
                          const estimator::UpdateParams& u, Mode mode, double resample_ratio,
                          uint64_t seed, uint64_t step, double u0, int32_t confirm_seen,
                          StepOut* host_out, cudaStream_t stream) {
  const unsigned int grid = blocks_for(b.m, kThreads);
  if (b.staged) {
    const unsigned int sgrid = blocks_for(b.m, kStagedThreads);
    const size_t shmem = sizeof(Particle) * kStagedThreads;
    if (mode == Mode::kThesis) {
      k_update<Mode::kThesis, true><<<sgrid, kStagedThreads, shmem, stream>>>(b, sc, u);
    } else {
      k_update<Mode::kFastSlam1, true><<<sgrid, kStagedThreads, shmem, stream>>>(b, sc, u);
    }
  } else if (mode == Mode::kThesis) {
    k_update<Mode::kThesis, false><<<grid, kThreads, 0, stream>>>(b, sc, u);
  } else {
    k_update<Mode::kFastSlam1, false><<<grid, kThreads, 0, stream>>>(b, sc, u);
  }
  cudaError_t err = cudaGetLastError();
  if (err != cudaSuccess) return err;
  k_weights<<<grid, kThreads, 0, stream>>>(b, resample_ratio, confirm_seen);
  err = cudaGetLastError();
  if (err != cudaSuccess) return err;
  if (mode == Mode::kThesis) {
    int32_t log2_n2 = 0;
    while ((1 << log2_n2) < b.n2) ++log2_n2;
    const int32_t leaves = b.n2 < kScanBlock ? b.n2 : kScanBlock;
    k_tree<<<static_cast<unsigned int>(b.n2 / leaves), static_cast<unsigned int>(leaves), 0,
             stream>>>(b, log2_n2);
    err = cudaGetLastError();
    if (err != cudaSuccess) return err;
    k_search_tree<<<grid, kThreads, 0, stream>>>(b, seed, step);
  } else {
    k_cdf<<<blocks_for(b.m, kScanBlock), kScanBlock, 0, stream>>>(b);
    err = cudaGetLastError();
    if (err != cudaSuccess) return err;
    k_search_systematic<<<grid, kThreads, 0, stream>>>(b, u0);
  }
  err = cudaGetLastError();
  if (err != cudaSuccess) return err;
  k_gather<<<blocks_for(static_cast<int64_t>(b.m) * 32, kThreads), kThreads, 0, stream>>>(b);
  err = cudaGetLastError();
  if (err != cudaSuccess) return err;
  return cudaMemcpyAsync(host_out, b.out, sizeof(StepOut), cudaMemcpyDeviceToHost, stream);
}

}  // namespace poleslam::cuda_backend
