// cuda/src/filter_kernels.cu: kernels of the CUDA backend (see filter_kernels.hpp).
//
// Kernels per step (docs/cuda_backend.md):
//   predict: k_predict (motion + estimate, one launch)
//   update:  k_update (association/EKF/weight + max) -> k_weights (exp, fixed-point weights and
//            their CDF, Neff, estimate, map, resampling decision) -> [k_draws (thesis)] ->
//            k_counts -> k_fill (the last three return at once unless the device decided to
//            resample) -> one D2H copy.
#include <cuda_runtime.h>

#include <climits>
#include <cstddef>
#include <type_traits>

#include "estimator/particle_steps.hpp"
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

// ---------------------------------------------------------------------------------------------
// The particle store: word w of particle i at words[w * pitch + i] (filter_kernels.hpp)
// ---------------------------------------------------------------------------------------------

constexpr int word_of(size_t byte_offset) {
  return static_cast<int>(byte_offset / 4);
}
constexpr int kWordX = word_of(offsetof(Particle, pose) + offsetof(Pose2, x_m));
constexpr int kWordY = word_of(offsetof(Particle, pose) + offsetof(Pose2, y_m));
constexpr int kWordTheta = word_of(offsetof(Particle, pose) + offsetof(Pose2, theta_rad));
constexpr int kWordLogW = word_of(offsetof(Particle, log_w));
constexpr int kWordN = word_of(offsetof(Particle, n));
constexpr int kWordPxx = word_of(offsetof(Particle, pxx));
constexpr int kWordSeen = word_of(offsetof(Particle, seen));
constexpr int kWordMisses = word_of(offsetof(Particle, misses));
constexpr int kWordLastSeen = word_of(offsetof(Particle, last_seen));
constexpr int kWordId = word_of(offsetof(Particle, id));
constexpr int kWordUid = word_of(offsetof(Particle, uid));
static_assert(kWordPxx + 3 * estimator::kMaxLandmarks == kWordSeen &&
                  kWordSeen + estimator::kMaxLandmarks == kWordMisses &&
                  kWordMisses + estimator::kMaxLandmarks == kWordLastSeen,
              "the words thesis mode skips are two runs: the covariances and the misses");

/// Words loaded before the first of them is stored, when copying a particle: a thread's copy is
/// one memory latency per batch, not per word. (Where source and destination are both global,
/// the compiler may not move a load above an earlier store, which could alias it: copied a word
/// at a time, 205 words were 205 latencies in a row, ~45 us per particle on an H100.)
constexpr int kCopyBatch = 16;

/// Copies the words [kBegin, kEnd): st(w, ld(w)), in batches of kCopyBatch loads.
template <int kBegin, int kEnd, typename Ld, typename St>
__device__ __forceinline__ void copy_run(Ld ld, St st) {
#pragma unroll
  for (int w0 = kBegin; w0 < kEnd; w0 += kCopyBatch) {
    uint32_t v[kCopyBatch];
#pragma unroll
    for (int k = 0; k < kCopyBatch; ++k) {
      if (w0 + k < kEnd) v[k] = ld(w0 + k);
    }
#pragma unroll
    for (int k = 0; k < kCopyBatch; ++k) {
      if (w0 + k < kEnd) st(w0 + k, v[k]);
    }
  }
}

/// st(w, ld(w)) for every word the mode uses, in increasing order. Thesis mode never writes a
/// landmark covariance or a miss count (particle_set_landmark sets them 0, nothing else touches
/// them), so those words stay 0 on the device and are neither loaded nor stored.
template <Mode kMode, typename Ld, typename St>
__device__ __forceinline__ void copy_used_words(Ld ld, St st) {
  if (kMode == Mode::kThesis) {
    copy_run<0, kWordPxx>(ld, st);
    copy_run<kWordSeen, kWordMisses>(ld, st);
    copy_run<kWordLastSeen, kParticleWords>(ld, st);
  } else {
    copy_run<0, kParticleWords>(ld, st);
  }
}

/// The words a mode does not use, set 0 in a particle copy (so the copy is the CPU's particle).
template <Mode kMode>
__device__ __forceinline__ void zero_unused_words(uint32_t* p) {
  if (kMode == Mode::kThesis) {
    for (int w = kWordPxx; w < kWordSeen; ++w) p[w] = 0u;
    for (int w = kWordMisses; w < kWordLastSeen; ++w) p[w] = 0u;
  }
}

/// One of the two particle stores (DeviceBuffers::words).
struct Store {
  uint32_t* w;
  int64_t pitch;
};

__device__ __forceinline__ Store store_at(const DeviceBuffers& b, int32_t which) {
  return Store{b.words[which], b.pitch};
}

__device__ __forceinline__ uint32_t* word_ptr(const Store& s, int w, int32_t i) {
  return s.w + static_cast<int64_t>(w) * s.pitch + i;
}

__device__ __forceinline__ Pose2 load_pose(const Store& s, int32_t i) {
  return Pose2{__uint_as_float(*word_ptr(s, kWordX, i)), __uint_as_float(*word_ptr(s, kWordY, i)),
               __uint_as_float(*word_ptr(s, kWordTheta, i))};
}

__device__ __forceinline__ void store_pose(const Store& s, int32_t i, const Pose2& p) {
  *word_ptr(s, kWordX, i) = __float_as_uint(p.x_m);
  *word_ptr(s, kWordY, i) = __float_as_uint(p.y_m);
  *word_ptr(s, kWordTheta, i) = __float_as_uint(p.theta_rad);
}

__device__ __forceinline__ float load_log_w(const Store& s, int32_t i) {
  return __uint_as_float(*word_ptr(s, kWordLogW, i));
}

__device__ __forceinline__ void store_log_w(const Store& s, int32_t i, float lw) {
  *word_ptr(s, kWordLogW, i) = __float_as_uint(lw);
}

/// Particle i into p (the words of a Particle; local or shared memory).
template <Mode kMode>
__device__ __forceinline__ void load_particle(const Store& s, int32_t i, uint32_t* p) {
  copy_used_words<kMode>([&](int w) { return *word_ptr(s, w, i); },
                         [&](int w, uint32_t x) { p[w] = x; });
  zero_unused_words<kMode>(p);
}

template <Mode kMode>
__device__ __forceinline__ void store_particle(const Store& s, int32_t i, const uint32_t* p) {
  copy_used_words<kMode>([&](int w) { return p[w]; },
                         [&](int w, uint32_t x) { *word_ptr(s, w, i) = x; });
}

// A ThesisParticle's words are the words thesis mode uses, in order: the three runs of
// copy_used_words<kThesis> one after another.
constexpr int kThesisSeenShift = kWordSeen - kWordPxx;  // word w of a run at t[w - shift]
constexpr int kThesisLastSeenShift = kWordLastSeen - kWordPxx - estimator::kMaxLandmarks;
/// Where Particle word w (one thesis mode uses) lies in a ThesisParticle.
__host__ __device__ constexpr int thesis_index(int w) {
  return w < kWordPxx ? w : (w < kWordMisses ? w - kThesisSeenShift : w - kThesisLastSeenShift);
}
static_assert(thesis_index(kWordSeen) == offsetof(estimator::ThesisParticle, seen) / 4 &&
                  thesis_index(kWordLastSeen) ==
                      offsetof(estimator::ThesisParticle, last_seen) / 4 &&
                  thesis_index(kParticleWords - 1) + 1 == sizeof(estimator::ThesisParticle) / 4,
              "a ThesisParticle is the words thesis mode uses, in order");

/// Particle i (thesis mode) into the ThesisParticle words t, and back.
__device__ __forceinline__ void load_thesis_particle(const Store& s, int32_t i, uint32_t* t) {
  copy_used_words<Mode::kThesis>([&](int w) { return *word_ptr(s, w, i); },
                                 [&](int w, uint32_t x) { t[thesis_index(w)] = x; });
}

__device__ __forceinline__ void store_thesis_particle(const Store& s, int32_t i,
                                                      const uint32_t* t) {
  copy_used_words<Mode::kThesis>([&](int w) { return t[thesis_index(w)]; },
                                 [&](int w, uint32_t x) { *word_ptr(s, w, i) = x; });
}

/// The staged fastslam update's record (DeviceBuffers::stage_record): a whole Particle, an
/// estimator::SplitParticle, or an estimator::MeansParticle.
constexpr int kRecordFull = 0;
constexpr int kRecordSplit = 1;
constexpr int kRecordMeans = 2;

/// 32-bit words per particle in the staged update's shared memory: a ThesisParticle (thesis
/// mode), else the record kRecord.
template <Mode kMode, int kRecord>
constexpr int kStagedWords =
    kMode == Mode::kThesis
        ? static_cast<int>(sizeof(estimator::ThesisParticle) / 4)
        : (kRecord == kRecordSplit
               ? static_cast<int>(sizeof(estimator::SplitParticle) / 4)
               : (kRecord == kRecordMeans ? static_cast<int>(sizeof(estimator::MeansParticle) / 4)
                                          : kParticleWords));
static_assert(sizeof(estimator::SplitParticle) % 8 == 0 &&
                  offsetof(estimator::SplitParticle, misses) >= 4 * kWordMisses,
              "SplitParticles stay 8-byte aligned one after another; its record is the words "
              "before the miss counts");
static_assert(sizeof(estimator::MeansParticle) % 8 == 0 &&
                  offsetof(estimator::MeansParticle, seen) == 4 * kWordPxx &&
                  offsetof(estimator::MeansParticle, pxx) >=
                      4 * (kWordPxx + estimator::kMaxLandmarks),
              "a MeansParticle's record is the words before the covariances, then the sighting "
              "counts");

/// Where a kernel reads particle i and writes it (DevState::gather). After a resampling in
/// gather mode, slot i of the new particles is slot ancestor[i] of the current store with log
/// weight 0 (the CPU backend's in-place copy, without the copy): the next kernel that reads
/// every particle (the update) reads it from there and writes it to slot i of the other store.
/// Motions before that update move only the poses: they read them from there too and write them
/// to the other store (kGatherPoseMoved), where the update then takes them.
struct Route {
  Store src;
  Store dst;
  bool gather;
  bool pose_moved;  ///< the poses are already at dst[i] (motions ran since the resampling)
  int32_t next;     ///< the current store once the gather is done
  __device__ int32_t source(const DeviceBuffers& b, int32_t i) const {
    return gather ? b.ancestor[i] : i;
  }
  /// Particle i's pose, wherever it is.
  __device__ Pose2 pose(const DeviceBuffers& b, int32_t i) const {
    return pose_moved ? load_pose(dst, i) : load_pose(src, source(b, i));
  }
};

constexpr int32_t kGatherPending = 1;    ///< DevState::gather: every word at src[ancestor[i]]
constexpr int32_t kGatherPoseMoved = 2;  ///< ... but the poses at dst[i]

/// Every block reads the route at its start; a kernel changes DevState::cur / gather only in its
/// last block (after every block has read it).
__device__ __forceinline__ Route route_of(const DeviceBuffers& b) {
  const int32_t cur = b.state->cur;
  const int32_t g = b.state->gather;
  const int32_t next = g != 0 ? 1 - cur : cur;
  return Route{store_at(b, cur), store_at(b, next), g != 0, g == kGatherPoseMoved, next};
}

/// The current store (no gather may be pending: after a kernel that took the route).
__device__ __forceinline__ Store current(const DeviceBuffers& b) {
  return store_at(b, b.state->cur);
}

/// A pending gather of particle i done by copying: every word from the route's source slot
/// (log weight 0; the pose words are left alone if the motions have moved them). For a reset
/// right after a resampling (the update does the gather otherwise).
__device__ __forceinline__ void gather_copy(const DeviceBuffers& b, const Route& r, int32_t i) {
  const int32_t si = r.source(b, i);
  copy_run<0, kParticleWords>([&](int w) { return __ldcg(word_ptr(r.src, w, si)); },
                              [&](int w, uint32_t x) {
                                if (r.pose_moved && (w == kWordX || w == kWordY || w == kWordTheta))
                                  return;
                                *word_ptr(r.dst, w, i) = w == kWordLogW ? 0u : x;
                              });
}

/// Particle i as a SplitParticle in the words t (the staged fastslam update): the record's words
/// (pose .. seen) from the route's source slot, and the four per-landmark arrays left in the
/// store, at slot i of the destination (moved there first from the source slot when a gather is
/// pending), where the update then reads and writes them.
__device__ __forceinline__ void load_split_particle(const DeviceBuffers& b, const Route& r,
                                                    int32_t i, uint32_t* t) {
  const int32_t si = r.source(b, i);
  copy_run<0, kWordMisses>([&](int w) { return *word_ptr(r.src, w, si); },
                           [&](int w, uint32_t x) { t[w] = x; });
  if (r.gather) {
    copy_run<kWordMisses, kParticleWords>([&](int w) { return __ldcg(word_ptr(r.src, w, si)); },
                                          [&](int w, uint32_t x) { *word_ptr(r.dst, w, i) = x; });
  }
  estimator::SplitParticle* q = reinterpret_cast<estimator::SplitParticle*>(t);
  const int64_t pitch = r.dst.pitch;
  q->misses = {reinterpret_cast<int32_t*>(word_ptr(r.dst, kWordMisses, i)), pitch};
  q->last_seen = {word_ptr(r.dst, kWordLastSeen, i), pitch};
  q->id = {reinterpret_cast<int32_t*>(word_ptr(r.dst, kWordId, i)), pitch};
  q->uid = {word_ptr(r.dst, kWordUid, i), pitch};
}

/// The record's words of a SplitParticle back to slot i of the store (the arrays are there).
__device__ __forceinline__ void store_split_particle(const Store& s, int32_t i, const uint32_t* t) {
  copy_run<0, kWordMisses>([&](int w) { return t[w]; },
                           [&](int w, uint32_t x) { *word_ptr(s, w, i) = x; });
}

/// Particle i as a MeansParticle in the words t: pose .. ly and the sighting counts in the
/// record, everything else left in the store at slot i of the destination (as
/// load_split_particle).
__device__ __forceinline__ void load_means_particle(const DeviceBuffers& b, const Route& r,
                                                    int32_t i, uint32_t* t) {
  constexpr int kSeenAt = kWordPxx;  // the sighting counts follow ly in the record
  const int32_t si = r.source(b, i);
  copy_run<0, kWordPxx>([&](int w) { return *word_ptr(r.src, w, si); },
                        [&](int w, uint32_t x) { t[w] = x; });
  copy_run<kWordSeen, kWordMisses>([&](int w) { return *word_ptr(r.src, w, si); },
                                   [&](int w, uint32_t x) { t[w - kWordSeen + kSeenAt] = x; });
  if (r.gather) {
    const auto ld = [&](int w) { return __ldcg(word_ptr(r.src, w, si)); };
    const auto st = [&](int w, uint32_t x) { *word_ptr(r.dst, w, i) = x; };
    copy_run<kWordPxx, kWordSeen>(ld, st);
    copy_run<kWordMisses, kParticleWords>(ld, st);
  }
  estimator::MeansParticle* q = reinterpret_cast<estimator::MeansParticle*>(t);
  const int64_t pitch = r.dst.pitch;
  const auto col = [&](int w) { return word_ptr(r.dst, w, i); };
  q->pxx = {reinterpret_cast<float*>(col(kWordPxx)), pitch};
  q->pxy = {reinterpret_cast<float*>(col(kWordPxx + estimator::kMaxLandmarks)), pitch};
  q->pyy = {reinterpret_cast<float*>(col(kWordPxx + 2 * estimator::kMaxLandmarks)), pitch};
  q->misses = {reinterpret_cast<int32_t*>(col(kWordMisses)), pitch};
  q->last_seen = {col(kWordLastSeen), pitch};
  q->id = {reinterpret_cast<int32_t*>(col(kWordId)), pitch};
  q->uid = {col(kWordUid), pitch};
}

/// The record's words of a MeansParticle back to slot i of the store.
__device__ __forceinline__ void store_means_particle(const Store& s, int32_t i, const uint32_t* t) {
  constexpr int kSeenAt = kWordPxx;
  copy_run<0, kWordPxx>([&](int w) { return t[w]; },
                        [&](int w, uint32_t x) { *word_ptr(s, w, i) = x; });
  copy_run<kWordSeen, kWordMisses>([&](int w) { return t[w - kWordSeen + kSeenAt]; },
                                   [&](int w, uint32_t x) { *word_ptr(s, w, i) = x; });
}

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

/// One motion of particle `index` (the CPU backend's run_motion for one particle).
__device__ __forceinline__ void apply_motion(Particle* p, const MotionIn& in,
                                             const estimator::RobotGeometry& g, Mode mode,
                                             uint64_t seed, uint32_t index) {
  const RngKey key{seed, in.step, index, RngStream::kMotion};
  if (mode == Mode::kFastSlam2) {
    // Without noise; the motion's spread is drawn at the update (or now, after a long gap).
    const estimator::NormalPair none{0.0f, 0.0f};
    if (in.twist) {
      estimator::particle_apply_twist(p, in.a, in.b, in.c, in.noise, mode, none);
    } else {
      estimator::particle_apply_wheels(p, in.a, in.b, g, in.noise, mode, none);
    }
    if (in.diffuse) estimator::particle_diffuse(p, in.q, estimator::rng_normals4(key, 0));
  } else if (in.twist) {
    estimator::particle_predict_twist(p, in.a, in.b, in.c, in.noise, mode, key);
  } else {
    estimator::particle_predict_wheels(p, in.a, in.b, g, in.noise, mode, key);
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
  const Route r = route_of(b);
  double v[12] = {};
  if (i < b.m) {
    // particle_reset writes the pose, log weight and count only (stale landmark slots stay, as
    // on the CPU backend: so a reset right after a gather resampling does the gather first).
    if (r.gather) gather_copy(b, r, i);
    Particle p;
    estimator::particle_init(&p, start, sigma_xy, sigma_th,
                             RngKey{seed, 0, static_cast<uint32_t>(i), RngStream::kInit});
    store_pose(r.dst, i, p.pose);
    store_log_w(r.dst, i, p.log_w);
    *word_ptr(r.dst, kWordN, i) = static_cast<uint32_t>(p.n);
    b.e[i] = 1.0;
    b.ancestor[i] = i;
    accumulate(v, w0, p.pose, ref);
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
    b.state->best_moved = 0;
    b.state->ref_index = 0;
    b.state->cur = r.next;
    b.state->gather = 0;
  }
}

/// The pending motions (b.in), in order. kEstimate (a motion-only step): also the weighted moments
/// about the reference, the estimate's best particle after the motions, recomputed by thread 0 of
/// every block from its pose before them (kept in DevState) with the same function and keys, so
/// no block waits for another. Without it: the motions alone, for the stage-timed graphs (a step
/// with an update otherwise moves the particles in k_update).
template <bool kEstimate>
__global__ void __launch_bounds__(kThreads)
    k_predict(DeviceBuffers b, estimator::RobotGeometry g, Mode mode, uint64_t seed) {
  __shared__ MotionIn motion[kMaxPendingMotions];
  __shared__ alignas(Particle) unsigned char tmp_raw[kEstimate ? sizeof(Particle) : 4];
  const int32_t n = b.in->n_motion;
  if (static_cast<int32_t>(threadIdx.x) < n) motion[threadIdx.x] = b.in->motion[threadIdx.x];
  __syncthreads();
  Pose2 ref{};
  if (kEstimate) {
    Particle* tmp = reinterpret_cast<Particle*>(tmp_raw);
    if (threadIdx.x == 0) {
      tmp->pose = b.state->best_pose;
      const uint32_t best = static_cast<uint32_t>(b.state->ref_index);
      for (int32_t k = 0; k < n; ++k) apply_motion(tmp, motion[k], g, mode, seed, best);
    }
    __syncthreads();
    ref = tmp->pose;
  }
  const int32_t i = static_cast<int32_t>(blockIdx.x * blockDim.x + threadIdx.x);
  const Route r = route_of(b);
  double v[12] = {};
  if (i < b.m) {
    Particle p;  // the motion touches the pose only
    // A gather pending (motions after a resampling, before the update): the pose from where it
    // is, to the store the gather fills.
    p.pose = r.pose(b, i);
    for (int32_t k = 0; k < n; ++k) {
      apply_motion(&p, motion[k], g, mode, seed, static_cast<uint32_t>(i));
    }
    store_pose(r.dst, i, p.pose);
    if (kEstimate) accumulate(v, b.e[i] * b.state->scale, p.pose, ref);
  }
  if (!kEstimate) {
    // The poses of a pending gather moved: the last block says so. (r.gather is the same in
    // every block.)
    if (r.gather && !r.pose_moved && last_block_done(&b.state->tickets[kTicketPredict]) &&
        threadIdx.x == 0) {
      b.state->tickets[kTicketPredict] = 0u;
      b.state->gather = kGatherPoseMoved;
    }
    return;
  }
  if (reduce_moments(v, b.moments, &b.state->tickets[kTicketPredict])) {
    finalize_pose(v, 1.0, ref, b.out);
    b.state->best_pose = ref;
    if (r.gather) b.state->gather = kGatherPoseMoved;
  }
}

// ---------------------------------------------------------------------------------------------
// Measurement update
// ---------------------------------------------------------------------------------------------

struct MaxItem {
  float v;
  int32_t idx;
  uint32_t drops;
  uint32_t evictions;
  uint32_t recalls;
};

constexpr MaxItem kNoMax{-INFINITY, INT_MAX, 0u, 0u, 0u};

/// Max log weight, lowest index on ties; a NaN never wins (the CPU backend's scan from -inf with
/// strict comparisons). Commutative and associative, so any combining order gives the CPU's
/// result.
__device__ __forceinline__ MaxItem combine(const MaxItem& a, const MaxItem& b) {
  const bool take_b = b.v > a.v || (b.v == a.v && b.idx < a.idx);
  MaxItem r = take_b ? b : a;
  r.drops = a.drops + b.drops;
  r.evictions = a.evictions + b.evictions;
  r.recalls = a.recalls + b.recalls;
  return r;
}

__device__ __forceinline__ MaxItem shfl_down(const MaxItem& x, int off) {
  MaxItem r;
  r.v = __shfl_down_sync(kFull, x.v, off);
  r.idx = __shfl_down_sync(kFull, x.idx, off);
  r.drops = __shfl_down_sync(kFull, x.drops, off);
  r.evictions = __shfl_down_sync(kFull, x.evictions, off);
  r.recalls = __shfl_down_sync(kFull, x.recalls, off);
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
    x = lane < nw ? sh[lane] : kNoMax;
    for (int off = 16; off > 0; off >>= 1) x = combine(x, shfl_down(x, off));
  }
  __syncthreads();
  return x;
}

/// The step's pending motions (b.in, none in an update-only step) and the measurement update of
/// each particle: one particle's update depends only on its own motion, so the two share a kernel
/// and the particle is read and written once (each word coalesced across the warp).
///
/// The per-particle functions take a Particle*, so the particle is copied out of the store first:
/// kStaged, into shared memory (kStagedThreads particles per block, 52 KiB, which bounds the
/// block count per multiprocessor); otherwise into the thread's local memory (interleaved per
/// thread, so a warp's accesses to the same field are coalesced too).
/// kLean (fastslam modes): the pair table is estimator::LeanPairTable, whose candidates are
/// evaluated one at a time and which stores only the kept entries' outputs, not PairTable's
/// batches (its local-memory traffic: docs/performance.md); the same bits either way.
/// kRecord (staged fastslam modes): the staged record, kRecordSplit an estimator::SplitParticle
/// (568 bytes instead of 820: more blocks per multiprocessor, the rarely touched arrays left in
/// the store), kRecordMeans an estimator::MeansParticle (376 bytes).
template <Mode kMode, bool kStaged, bool kLean = false, int kRecord = kRecordFull>
__global__ void __launch_bounds__(kThreads)
    k_update(DeviceBuffers b, const __grid_constant__ estimator::UpdateParams u,
             estimator::RobotGeometry g, uint64_t seed, int32_t with_motions) {
  extern __shared__ __align__(16) uint32_t stage[];
  // (The motions are read from global memory: the staged variant's shared memory is full.)
  const int32_t n_motion = with_motions ? b.in->n_motion : 0;
  // The scan context (read by every particle many times) in shared memory. Aligned as the
  // struct it is read as: a plain word array is only 4-byte aligned, and FastSLAM 2.0 reads the
  // 64-bit rng_seed/rng_step from it (a misaligned 8-byte shared load is a launch failure on the
  // GPU, where x86 would not mind).
  __shared__ alignas(estimator::ScanContext) uint32_t sc_words[sizeof(estimator::ScanContext) / 4];
  static_assert(sizeof(estimator::ScanContext) % 4 == 0, "copied as 32-bit words");
  for (int w = threadIdx.x; w < static_cast<int>(sizeof(sc_words) / 4); w += blockDim.x) {
    sc_words[w] = reinterpret_cast<const uint32_t*>(&b.in->sc)[w];
  }
  __syncthreads();
  const estimator::ScanContext& sc = *reinterpret_cast<const estimator::ScanContext*>(sc_words);
  const int32_t i = static_cast<int32_t>(blockIdx.x * blockDim.x + threadIdx.x);
  // Staged thesis mode keeps ThesisParticles (only the words it uses), the fastslam modes
  // SplitParticles (kRecord): more per multiprocessor.
  constexpr bool kCompact = kStaged && kMode == Mode::kThesis;
  constexpr int kRec = kStaged && kMode != Mode::kThesis ? kRecord : kRecordFull;
  constexpr bool kSplitRecord = kRec == kRecordSplit;
  constexpr bool kMeansRecord = kRec == kRecordMeans;
  using P = std::conditional_t<
      kCompact, estimator::ThesisParticle,
      std::conditional_t<kSplitRecord, estimator::SplitParticle,
                         std::conditional_t<kMeansRecord, estimator::MeansParticle, Particle>>>;
  constexpr int kWords = kStagedWords<kMode, kRec>;
  Particle local;
  uint32_t* pw = kStaged ? stage + threadIdx.x * kWords : reinterpret_cast<uint32_t*>(&local);
  static_assert(!kStaged || (4 * kWords) % alignof(P) == 0, "staged particles stay aligned");
  P* p = reinterpret_cast<P*>(pw);
  MaxItem it = kNoMax;
  const Route r = route_of(b);
  if (i < b.m) {
    // After a gather resampling: the ancestor's words, log weight 0 (the CPU's copy plan).
    if constexpr (kCompact) {
      load_thesis_particle(r.src, r.source(b, i), pw);
    } else if constexpr (kSplitRecord) {
      load_split_particle(b, r, i, pw);
    } else if constexpr (kMeansRecord) {
      load_means_particle(b, r, i, pw);
    } else {
      load_particle<kMode>(r.src, r.source(b, i), pw);
    }
    if (r.gather) {
      p->log_w = 0.0f;
      if (r.pose_moved) p->pose = load_pose(r.dst, i);
    }
    if (n_motion > 0) {
      Particle mp;  // the motions touch the pose only
      mp.pose = p->pose;
      for (int32_t k = 0; k < n_motion; ++k) {
        apply_motion(&mp, b.in->motion[k], g, kMode, seed, static_cast<uint32_t>(i));
      }
      p->pose = mp.pose;
    }
    // The update's sigmas come with the step (noise adaptation, noise_adapt.hpp).
    estimator::UpdateParams us = u;
    us.sigma_range_m = b.in->sigma_range_m;
    us.sigma_range_rel = b.in->sigma_range_rel;
    us.sigma_bearing_rad = b.in->sigma_bearing_rad;
    estimator::ParticleUpdateStats ps{};
    if constexpr (kMode == Mode::kThesis) {
      estimator::thesis_update_particle(p, sc, us, &ps);
    } else if constexpr (kMode == Mode::kFastSlam2) {
      using Table = std::conditional_t<kLean, estimator::LeanPairTable, estimator::PairTable>;
      estimator::fastslam2_update_particle<Table>(p, sc, us, static_cast<uint32_t>(i), &ps);
    } else {
      using Table = std::conditional_t<kLean, estimator::LeanPairTable, estimator::PairTable>;
      estimator::fastslam1_update_particle<Table>(p, sc, us, &ps);
    }
    b.pstats[i] = ps;
    it = MaxItem{p->log_w, i, ps.map_full_drops, ps.map_full_evictions, ps.recalled};
    if constexpr (kCompact) {
      store_thesis_particle(r.dst, i, pw);
    } else if constexpr (kSplitRecord) {
      store_split_particle(r.dst, i, pw);
    } else if constexpr (kMeansRecord) {
      store_means_particle(r.dst, i, pw);
    } else {
      store_particle<kMode>(r.dst, i, pw);
    }
  }
  it = block_max(it);
  if (threadIdx.x == 0) {
    b.maxp[blockIdx.x] = MaxPartial{it.v, it.idx, it.drops, it.evictions, it.recalls};
  }
  unsigned int* ticket = &b.state->tickets[kTicketUpdate];
  if (!last_block_done(ticket)) return;
  MaxItem acc = kNoMax;
  for (unsigned int k = threadIdx.x; k < gridDim.x; k += blockDim.x) {
    const MaxPartial* q = &b.maxp[k];
    const MaxItem x{__ldcg(&q->max_lw), __ldcg(&q->argmax), __ldcg(&q->drops),
                    __ldcg(&q->evictions), __ldcg(&q->recalls)};
    acc = combine(acc, x);
  }
  acc = block_max(acc);
  if (threadIdx.x == 0) {
    *ticket = 0u;
    // Every log weight NaN or -inf, or one +inf: the CPU backend restarts the weights (all log
    // weights 0, max 0, best 0).
    const bool bad = !isfinite(acc.v);
    b.state->nonfinite = bad ? 1 : 0;
    b.state->max_lw = bad ? 0.0f : acc.v;
    b.state->best = bad ? 0 : acc.idx;
    b.out->drops = acc.drops;
    b.out->evictions = acc.evictions;
    b.out->recalls = acc.recalls;
    b.state->cur = r.next;
    b.state->gather = 0;
  }
}

// ---------------------------------------------------------------------------------------------
// Integer scans and sums (exact, so any order gives the same result)
// ---------------------------------------------------------------------------------------------

/// Inclusive scan over the block (blockDim.x a multiple of 32, at most 1024); *total (if set)
/// receives the block's total in every thread.
__device__ uint64_t block_inclusive_scan(uint64_t x, uint64_t* warp_tot, uint64_t* total) {
  const int lane = threadIdx.x & 31;
  const int warp = threadIdx.x >> 5;
  const int nw = static_cast<int>(blockDim.x >> 5);
  for (int off = 1; off < 32; off <<= 1) {
    const uint64_t y = __shfl_up_sync(kFull, x, off);
    if (lane >= off) x += y;
  }
  if (lane == 31) warp_tot[warp] = x;
  __syncthreads();
  if (warp == 0) {
    uint64_t t = lane < nw ? warp_tot[lane] : 0u;
    for (int off = 1; off < 32; off <<= 1) {
      const uint64_t y = __shfl_up_sync(kFull, t, off);
      if (lane >= off) t += y;
    }
    warp_tot[lane] = t;  // inclusive scan of the warp totals
  }
  __syncthreads();
  if (warp > 0) x += warp_tot[warp - 1];
  if (total != nullptr) *total = warp_tot[nw - 1];
  __syncthreads();  // warp_tot may be reused
  return x;
}

/// In the last block: off[k] = sum of tot(j) for j < k over the grid's blocks (exclusive scan of
/// the block totals, in chunks of blockDim.x with a carry; off may be where tot reads from).
/// @return the grand total (all threads).
template <typename Total>
__device__ uint64_t scan_block_totals(const Total& tot, uint64_t* off, uint64_t* warp_tot) {
  uint64_t carry = 0;
  const unsigned int nb = gridDim.x;
  for (unsigned int base = 0; base < nb; base += blockDim.x) {
    const unsigned int k = base + threadIdx.x;
    const uint64_t t = k < nb ? tot(k) : 0u;
    uint64_t chunk = 0;
    const uint64_t incl = block_inclusive_scan(t, warp_tot, &chunk);
    if (k < nb) off[k] = carry + incl - t;
    carry += chunk;
  }
  return carry;
}

__device__ __forceinline__ estimator::U128 shfl_down(const estimator::U128& x, int off) {
  return estimator::U128{__shfl_down_sync(kFull, x.hi, off), __shfl_down_sync(kFull, x.lo, off)};
}

/// Block sum of a 128-bit value; the total is valid in thread 0.
__device__ estimator::U128 block_sum_u128(estimator::U128 x) {
  __shared__ estimator::U128 sh[32];
  for (int off = 16; off > 0; off >>= 1) x = estimator::u128_add(x, shfl_down(x, off));
  const int lane = threadIdx.x & 31;
  const int warp = threadIdx.x >> 5;
  if (lane == 0) sh[warp] = x;
  __syncthreads();
  if (warp == 0) {
    const int nw = static_cast<int>(blockDim.x >> 5);
    x = lane < nw ? sh[lane] : estimator::U128{0u, 0u};
    for (int off = 16; off > 0; off >>= 1) x = estimator::u128_add(x, shfl_down(x, off));
  }
  __syncthreads();
  return x;
}

/// A cumulative sum stored as per-block inclusive scans plus exclusive block offsets:
/// value(s) = off[block of s] + loc[s], masked (the copy plan packs two sums in one word).
struct BlockedSum {
  const uint64_t* loc;
  const uint64_t* off;
  uint64_t mask;
  int shift;
  __device__ uint64_t operator()(int32_t s) const {
    return ((__ldcg(&off[s / kThreads]) + __ldcg(&loc[s])) >> shift) & mask;
  }
};

// ---------------------------------------------------------------------------------------------
// Weights, estimate and the resampling decision
// ---------------------------------------------------------------------------------------------

/// Relative and fixed-point weights (estimator/resample.hpp), the block-local CDF of the fixed
/// weights, and the moments; the last block adds everything up: mean pose, covariance, Neff from
/// the exact fixed-point sums (so the resampling decision is the CPU backend's), the CDF's
/// block offsets, the published map, and the decision.
__global__ void __launch_bounds__(kThreads)
    k_weights(DeviceBuffers b, double resample_ratio, int32_t confirm_seen) {
  __shared__ uint64_t warp_tot[32];
  __shared__ double sh[32][12];
  const bool restart = b.state->nonfinite != 0;
  const float max_lw = b.state->max_lw;
  const int32_t best = b.state->best;
  const Store cs = current(b);            // k_update has done any gather
  const Pose2 ref = load_pose(cs, best);  // poses do not change in this kernel
  const int32_t frac_bits = estimator::weight_fixed_bits(b.m);
  const int32_t i = static_cast<int32_t>(blockIdx.x * blockDim.x + threadIdx.x);
  double v[12] = {};
  uint64_t q = 0;
  if (i < b.m) {
    // Log weights stay relative to the best particle so they never drift out of range.
    const float lw = (restart ? 0.0f : load_log_w(cs, i)) - max_lw;
    store_log_w(cs, i, lw);
    const double e = estimator::relative_weight(lw);
    q = estimator::weight_to_fixed(e, frac_bits);
    b.e[i] = e;
    accumulate(v, e, load_pose(cs, i), ref);
  }
  uint64_t block_q = 0;
  const uint64_t c = block_inclusive_scan(q, warp_tot, &block_q);
  if (i < b.m) b.cdf_loc[i] = c;
  const estimator::U128 q2 = block_sum_u128(estimator::u128_mul(q, q));
  block_sum<12>(v, sh);
  if (threadIdx.x == 0) {
    b.fixed[blockIdx.x] = FixedPartial{block_q, q2};
    for (int k = 0; k < 12; ++k) b.moments[blockIdx.x].v[k] = v[k];
  }
  unsigned int* ticket = &b.state->tickets[kTicketWeights];
  if (!last_block_done(ticket)) return;
  // The last block: totals in a fixed order.
  for (int k = 0; k < 12; ++k) v[k] = 0.0;
  estimator::U128 s2{0u, 0u};
  for (unsigned int k = threadIdx.x; k < gridDim.x; k += blockDim.x) {
    for (int j = 0; j < 12; ++j) v[j] += __ldcg(&b.moments[k].v[j]);
    s2 = estimator::u128_add(
        s2, estimator::U128{__ldcg(&b.fixed[k].sum_sq.hi), __ldcg(&b.fixed[k].sum_sq.lo)});
  }
  block_sum<12>(v, sh);
  s2 = block_sum_u128(s2);
  const FixedPartial* fp = b.fixed;
  const uint64_t total_q =
      scan_block_totals([fp](unsigned int k) { return __ldcg(&fp[k].sum); }, b.cdf_off, warp_tot);
  // The best particle, for the published map: all words (so no mode's unused words matter),
  // a few per thread of this block (from one thread, 205 loads were a serial chain at the end of
  // every step).
  __shared__ uint32_t best_words[kParticleWords];
  for (int w = threadIdx.x; w < kParticleWords; w += blockDim.x) {
    best_words[w] = *word_ptr(cs, w, best);
  }
  __syncthreads();
  if (threadIdx.x != 0) return;
  *ticket = 0u;
  const double s = 1.0 / v[kW];
  const double neff = estimator::neff_from_fixed(total_q, s2);
  StepOut* out = b.out;
  finalize_pose(v, s, ref, out);
  out->neff = neff;
  out->best = best;
  out->new_best = best;
  out->nonfinite = restart ? 1 : 0;
  const int32_t rs = neff < resample_ratio * static_cast<double>(b.m) ? 1 : 0;
  out->resampled = rs;
  // The best particle's confirmed landmarks are the published map.
  const Particle& bp = *reinterpret_cast<const Particle*>(best_words);
  out->landmark_count = estimator::particle_confirmed_map(bp, confirm_seen, out->map);
  // For the host's site map and noise adaptation, from the best particle as the CPU backend.
  out->best_pose = ref;
  out->best_stats = b.pstats[best];
  b.state->scale = s;
  b.state->total_fixed = total_q;
  b.state->best_pose = ref;
  b.state->resample = rs;
  b.state->best_moved = 0;
  b.state->ref_index = best;
}

// ---------------------------------------------------------------------------------------------
// Resampling (every kernel returns at once unless k_weights decided to resample): copies per
// particle, then the CPU backend's in-place copy plan (resample_copy_plan): a particle drawn at
// least once keeps its slot, the extra copies in source order fill the empty slots in slot
// order. Sources are never destinations, so the copies need no second buffer.
// ---------------------------------------------------------------------------------------------

/// Thesis: draw k searches d_k (key {seed, step, k, kResample}) in the CDF and counts a copy of
/// the particle it lands on (integer atomics: the counts do not depend on their order). Lanes
/// of a warp that land on the same particle add once together (degenerate weights send every
/// draw to one particle).
__global__ void __launch_bounds__(kThreads) k_draws(DeviceBuffers b, uint64_t seed) {
  if (!b.state->resample) return;
  const int32_t i = static_cast<int32_t>(blockIdx.x * blockDim.x + threadIdx.x);
  if (i >= b.m) return;
  const RngKey key{seed, b.in->update_step, static_cast<uint32_t>(i), RngStream::kResample};
  const r123::Philox4x32::ctr_type r = estimator::rng_block(key, 0);
  const uint64_t d = estimator::multinomial_draw(b.state->total_fixed, r.v[0], r.v[1]);
  const int32_t s =
      estimator::cdf_search(BlockedSum{b.cdf_loc, b.cdf_off, ~uint64_t{0}, 0}, b.m, d);
  const unsigned int same = __match_any_sync(__activemask(), s);
  if ((threadIdx.x & 31) == static_cast<unsigned int>(__ffs(same) - 1)) {
    atomicAdd(&b.count[s], __popc(same));
  }
}

/// Copies per particle (systematic: from the positions below each CDF value; thesis: the draws'
/// counts), then per block inclusive scans of the copy plan's two counters packed in one word
/// (empty slot << 32 | extra copies; each sum stays below 2^23) and their block offsets.
template <bool kSystematic>
__global__ void __launch_bounds__(kThreads) k_counts(DeviceBuffers b) {
  if (!b.state->resample) return;
  __shared__ uint64_t warp_tot[32];
  __shared__ int32_t below[kThreads];
  const int32_t i = static_cast<int32_t>(blockIdx.x * blockDim.x + threadIdx.x);
  int32_t cnt = 0;
  if (kSystematic) {
    const BlockedSum cdf{b.cdf_loc, b.cdf_off, ~uint64_t{0}, 0};
    const estimator::SystematicGrid g =
        estimator::systematic_grid(b.state->total_fixed, b.m, b.in->sys_hi, b.in->sys_lo);
    const int32_t k = i < b.m ? estimator::systematic_positions_below(g, cdf(i)) : b.m;
    below[threadIdx.x] = k;
    __syncthreads();
    int32_t prev = 0;
    if (threadIdx.x > 0) {
      prev = below[threadIdx.x - 1];
    } else if (i > 0) {
      prev = estimator::systematic_positions_below(g, cdf(i - 1));
    }
    cnt = i < b.m ? k - prev : 0;
    if (i < b.m) b.count[i] = cnt;
  } else {
    cnt = i < b.m ? b.count[i] : 0;
  }
  const bool hole = i < b.m && cnt == 0;
  const uint64_t x =
      (static_cast<uint64_t>(hole ? 1 : 0) << 32) | static_cast<uint64_t>(cnt > 1 ? cnt - 1 : 0);
  uint64_t block_total = 0;
  const uint64_t incl = block_inclusive_scan(x, warp_tot, &block_total);
  if (i < b.m) {
    b.plan_loc[i] = incl;
    b.ancestor[i] = i;  // the empty slots' sources follow in k_fill
  }
  // The best particle keeps its slot when it survived; otherwise slot 0 is reported (the CPU).
  if (i < b.m && i == b.state->best && cnt == 0) {
    b.out->new_best = 0;
    b.state->best_moved = 1;
    b.state->ref_index = 0;
  }
  if (threadIdx.x == 0) b.plan_off[blockIdx.x] = block_total;
  unsigned int* ticket = &b.state->tickets[kTicketResample];
  if (!last_block_done(ticket)) return;
  const uint64_t* tot = b.plan_off;
  scan_block_totals([tot](unsigned int k) { return __ldcg(&tot[k]); }, b.plan_off, warp_tot);
  if (threadIdx.x == 0) *ticket = 0u;
}

/// The copy plan: empty slot i, the h-th empty slot, takes the source of the h-th extra copy
/// (the first s whose inclusive extra-copy count exceeds h). Gather mode (the default) only
/// records it in ancestor[i] and leaves the copy to the next update (Route), which reads the
/// ancestors' words where it would have read the particle's own (motions before it move the
/// poses alone; a reset copies; a download reads through). Copy mode copies the words
/// here, each empty slot by its own thread (independent loads, all in flight together; the
/// empty slots of a warp and their sources, consecutive in rank, lie close together), and sets
/// every log weight 0. Then every weight is 1/m and the copy counts are 0 again for the next
/// resampling.
template <Mode kMode>
__global__ void __launch_bounds__(kThreads) k_fill(DeviceBuffers b) {
  if (!b.state->resample) return;
  const int32_t i = static_cast<int32_t>(blockIdx.x * blockDim.x + threadIdx.x);
  if (i >= b.m) return;
  const Store cs = current(b);
  if (b.count[i] == 0) {
    const uint64_t plan = __ldcg(&b.plan_off[blockIdx.x]) + b.plan_loc[i];
    const uint64_t rank = (plan >> 32) - 1;  // empty slots before this one
    const int32_t src =
        estimator::cdf_search(BlockedSum{b.plan_loc, b.plan_off, 0xffffffffu, 0}, b.m, rank);
    b.ancestor[i] = src;
    if (!b.gather_resample) {
      copy_used_words<kMode>([&](int w) { return __ldcg(word_ptr(cs, w, src)); },
                             [&](int w, uint32_t x) {
                               if (w != kWordLogW) *word_ptr(cs, w, i) = x;
                             });
    }
  }
  if (!b.gather_resample) store_log_w(cs, i, 0.0f);
  b.e[i] = 1.0;
  b.count[i] = 0;
  if (i == 0) {
    b.state->scale = 1.0 / static_cast<double>(b.m);
    // A best particle that lost its slot is reported as slot 0 (k_counts): the next motion
    // estimate's reference is then slot 0's pose (which this thread has just copied or
    // recorded, if slot 0 was empty).
    if (b.state->best_moved) {
      b.state->best_pose = load_pose(cs, b.gather_resample ? b.ancestor[0] : 0);
    }
    if (b.gather_resample) b.state->gather = kGatherPending;
  }
}

/// The particles as estimator::Particle records (downloads; a pending gather read through, not
/// done: the store stays as it is).
__global__ void __launch_bounds__(kThreads)
    k_to_records(DeviceBuffers b, Particle* out, int32_t count) {
  const int32_t i = static_cast<int32_t>(blockIdx.x * blockDim.x + threadIdx.x);
  if (i >= count) return;
  const Route r = route_of(b);
  const int32_t si = r.source(b, i);
  uint32_t* o = reinterpret_cast<uint32_t*>(out + i);
  copy_run<0, kParticleWords>(
      [&](int w) { return *word_ptr(r.src, w, si); },
      [&](int w, uint32_t x) { o[w] = r.gather && w == kWordLogW ? 0u : x; });
  if (r.pose_moved) reinterpret_cast<Particle*>(o)->pose = load_pose(r.dst, i);
}

inline unsigned int blocks_for(int64_t items, int64_t per_block) {
  return static_cast<unsigned int>((items + per_block - 1) / per_block);
}

}  // namespace

cudaError_t enqueue_records(const DeviceBuffers& b, Particle* out, int32_t count,
                            cudaStream_t stream) {
  k_to_records<<<blocks_for(count, kThreads), kThreads, 0, stream>>>(b, out, count);
  return cudaGetLastError();
}

cudaError_t enqueue_init(const DeviceBuffers& b, const Pose2& start, float sigma_xy,
                         float sigma_theta, uint64_t seed, StepOut* host_out, cudaStream_t stream) {
  k_init<<<blocks_for(b.m, kThreads), kThreads, 0, stream>>>(b, start, sigma_xy, sigma_theta, seed);
  const cudaError_t err = cudaGetLastError();
  if (err != cudaSuccess) return err;
  return cudaMemcpyAsync(host_out, b.out, sizeof(StepOut), cudaMemcpyDeviceToHost, stream);
}

namespace {

/// A stage mark: recorded as an event node of the captured graph (without the flag, capture would
/// take the record for a dependency between streams and leave it out of the graph).
cudaError_t record(cudaEvent_t e, cudaStream_t stream) {
  return cudaEventRecordWithFlags(e, stream, cudaEventRecordExternal);
}

/// One update kernel variant over the particles, `threads` a block.
template <Mode kMode, bool kStaged, bool kLean = false, int kRecord = kRecordFull>
void launch_update(const DeviceBuffers& b, const StepStatic& st, int32_t with, int32_t threads,
                   size_t shmem, cudaStream_t stream) {
  k_update<kMode, kStaged, kLean, kRecord><<<blocks_for(b.m, threads), threads, shmem, stream>>>(
      b, st.params, st.geometry, st.seed, with);
}

template <Mode kMode>
cudaError_t enqueue_update(const DeviceBuffers& b, const StepStatic& st, bool motions,
                           cudaStream_t stream, const cudaEvent_t* marks) {
  const unsigned int grid = blocks_for(b.m, kThreads);
  const int32_t with = motions ? 1 : 0;
  // Thesis mode has no pair table: one kernel either way.
  constexpr bool kCanLean = kMode != Mode::kThesis;
  const bool lean = kCanLean && b.lean_pairs != 0;
  if (b.update_threads == 0) {
    // (MeansParticles only with the lean table: a variant for measuring.)
    const int record = kCanLean ? b.stage_record : kRecordFull;
    const bool split = record == kRecordSplit;
    const bool means = lean && record == kRecordMeans;
    const size_t words = split   ? kStagedWords<kMode, kRecordSplit>
                         : means ? kStagedWords<kMode, kRecordMeans>
                                 : kStagedWords<kMode, kRecordFull>;
    const size_t shmem = sizeof(uint32_t) * words * b.staged_threads;
    const int32_t t = b.staged_threads;
    constexpr int kSplitRec = kCanLean ? kRecordSplit : kRecordFull;
    constexpr int kMeansRec = kCanLean ? kRecordMeans : kRecordFull;
    if (lean && split) {
      launch_update<kMode, true, kCanLean, kSplitRec>(b, st, with, t, shmem, stream);
    } else if (means) {
      launch_update<kMode, true, kCanLean, kMeansRec>(b, st, with, t, shmem, stream);
    } else if (split) {
      launch_update<kMode, true, false, kSplitRec>(b, st, with, t, shmem, stream);
    } else if (lean) {
      launch_update<kMode, true, kCanLean>(b, st, with, t, shmem, stream);
    } else {
      launch_update<kMode, true>(b, st, with, t, shmem, stream);
    }
  } else if (lean) {
    launch_update<kMode, false, kCanLean>(b, st, with, b.update_threads, 0, stream);
  } else {
    launch_update<kMode, false>(b, st, with, b.update_threads, 0, stream);
  }
  cudaError_t err = cudaGetLastError();
  if (err == cudaSuccess && marks != nullptr) err = record(marks[2], stream);
  if (err != cudaSuccess) return err;
  k_weights<<<grid, kThreads, 0, stream>>>(b, st.resample_ratio, st.confirm_seen);
  err = cudaGetLastError();
  if (err == cudaSuccess && marks != nullptr) err = record(marks[3], stream);
  if (err != cudaSuccess) return err;
  if (kMode == Mode::kThesis) {
    k_draws<<<grid, kThreads, 0, stream>>>(b, st.seed);
    err = cudaGetLastError();
    if (err != cudaSuccess) return err;
  }
  k_counts<kMode != Mode::kThesis><<<grid, kThreads, 0, stream>>>(b);
  err = cudaGetLastError();
  if (err != cudaSuccess) return err;
  k_fill<kMode><<<grid, kThreads, 0, stream>>>(b);
  err = cudaGetLastError();
  if (err == cudaSuccess && marks != nullptr) err = record(marks[4], stream);
  return err;
}

}  // namespace

cudaError_t prepare_kernels(int32_t carveout_percent) {
  // The update kernels: staged (the first kStagedKernels), then direct.
  constexpr int kStagedKernels = 11;
  const void* update[] = {
      reinterpret_cast<const void*>(k_update<Mode::kThesis, true>),
      reinterpret_cast<const void*>(k_update<Mode::kFastSlam1, true>),
      reinterpret_cast<const void*>(k_update<Mode::kFastSlam2, true>),
      reinterpret_cast<const void*>(k_update<Mode::kFastSlam1, true, true>),
      reinterpret_cast<const void*>(k_update<Mode::kFastSlam2, true, true>),
      reinterpret_cast<const void*>(k_update<Mode::kFastSlam1, true, true, kRecordSplit>),
      reinterpret_cast<const void*>(k_update<Mode::kFastSlam2, true, true, kRecordSplit>),
      reinterpret_cast<const void*>(k_update<Mode::kFastSlam1, true, false, kRecordSplit>),
      reinterpret_cast<const void*>(k_update<Mode::kFastSlam2, true, false, kRecordSplit>),
      reinterpret_cast<const void*>(k_update<Mode::kFastSlam1, true, true, kRecordMeans>),
      reinterpret_cast<const void*>(k_update<Mode::kFastSlam2, true, true, kRecordMeans>),
      reinterpret_cast<const void*>(k_update<Mode::kThesis, false>),
      reinterpret_cast<const void*>(k_update<Mode::kFastSlam1, false>),
      reinterpret_cast<const void*>(k_update<Mode::kFastSlam2, false>),
      reinterpret_cast<const void*>(k_update<Mode::kFastSlam1, false, true>),
      reinterpret_cast<const void*>(k_update<Mode::kFastSlam2, false, true>)};
  // The staged update keeps up to kMaxStagedThreads particles in shared memory: more than the
  // 48 KiB a block may use without opting in.
  const int bytes = static_cast<int>(sizeof(uint32_t) * kParticleWords * kMaxStagedThreads);
  for (int k = 0; k < kStagedKernels; ++k) {
    const cudaError_t err =
        cudaFuncSetAttribute(update[k], cudaFuncAttributeMaxDynamicSharedMemorySize, bytes);
    if (err != cudaSuccess) return err;
  }
  if (carveout_percent < 0) return cudaSuccess;  // the driver's choice
  // The per-particle update's pair table lives in local memory, cached in L1, which shares its
  // SRAM with shared memory: less shared memory means fewer staged blocks per multiprocessor and
  // more L1 for their local memory (measured: docs/performance.md).
  for (const void* f : update) {
    const cudaError_t err =
        cudaFuncSetAttribute(f, cudaFuncAttributePreferredSharedMemoryCarveout, carveout_percent);
    if (err != cudaSuccess) return err;
  }
  return cudaSuccess;
}

cudaError_t enqueue_step(const DeviceBuffers& b, const StepStatic& st, bool predict, bool update,
                         const StepIn* host_in, StepOut* host_out, cudaStream_t stream,
                         const cudaEvent_t* marks) {
  // A motion-only step needs neither the scan context nor the map back.
  const size_t in_bytes = update ? sizeof(StepIn) : offsetof(StepIn, sc);
  const size_t out_bytes = update ? sizeof(StepOut) : offsetof(StepOut, neff);
  cudaError_t err = cudaMemcpyAsync(b.in, host_in, in_bytes, cudaMemcpyHostToDevice, stream);
  if (err == cudaSuccess && marks != nullptr) err = record(marks[0], stream);
  if (err != cudaSuccess) return err;
  // With an update, k_update applies the motions itself, except in a stage-timed graph (marks),
  // which times them separately.
  const bool separate_motions = predict && (!update || marks != nullptr);
  if (separate_motions) {
    const unsigned int grid = blocks_for(b.m, kThreads);
    if (update) {
      k_predict<false><<<grid, kThreads, 0, stream>>>(b, st.geometry, st.mode, st.seed);
    } else {
      k_predict<true><<<grid, kThreads, 0, stream>>>(b, st.geometry, st.mode, st.seed);
    }
    err = cudaGetLastError();
    if (err != cudaSuccess) return err;
  }
  if (marks != nullptr) err = record(marks[1], stream);
  if (err == cudaSuccess && update) {
    const bool motions = predict && !separate_motions;
    switch (st.mode) {
      case Mode::kThesis:
        err = enqueue_update<Mode::kThesis>(b, st, motions, stream, marks);
        break;
      case Mode::kFastSlam2:
        err = enqueue_update<Mode::kFastSlam2>(b, st, motions, stream, marks);
        break;
      default:
        err = enqueue_update<Mode::kFastSlam1>(b, st, motions, stream, marks);
        break;
    }
  }
  if (err != cudaSuccess) return err;
  return cudaMemcpyAsync(host_out, b.out, out_bytes, cudaMemcpyDeviceToHost, stream);
}

}  // namespace poleslam::cuda_backend
