// estimator/src/weighted_cloud.hpp: the arithmetic over a weighted particle cloud that the SLAM
// filter (ParticleFilterCpu) and the Localizer share: normalising the log weights, the weighted
// mean pose and covariance, and the in-place copies of a resampling.
//
// Every reduction runs per block of kWeightBlock particles on the worker pool and then over the
// blocks in order, so its floating-point result is the same for any thread count. The fixed-point
// weights (resample.hpp) make Neff and the resampling draws exact in any order, which is what
// lets the CUDA backend reproduce them bit for bit. Internal to the estimator (not installed).
//
// P is any particle record with `Pose2 pose` and `float log_w`.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>

#include "estimator/angle.hpp"
#include "estimator/filter.hpp"
#include "estimator/resample.hpp"
#include "estimator/rng.hpp"
#include "estimator/worker_pool.hpp"

namespace poleslam::estimator {

constexpr int32_t kWeightBlock = 1024;

/// One block's partial sums (see the reductions below).
struct WeightBlock {
  float max_lw;
  int32_t argmax;
  double sum_w;
  uint64_t sum_q;  ///< fixed-point weights: exact in any order
  U128 sum_q2;
  double sx, sy, st;
  double cxx, cxy, cxt, cyy, cyt, ctt;
};

inline int32_t weight_block_count(int32_t particles) {
  return (particles + kWeightBlock - 1) / kWeightBlock;
}

/// The buffers of a cloud of m particles (borrowed; allocated by the owner's init()).
struct CloudBuffers {
  double* weights;      ///< m: normalised weights
  uint64_t* fixed;      ///< m: fixed-point weights, then their inclusive CDF (resampling)
  WeightBlock* blocks;  ///< weight_block_count(m)
  int32_t block_count;
  int32_t* copy_count;  ///< m: draws per particle of a resampling
  int32_t* copy_src;    ///< m: (source, destination) of each copy
  int32_t* copy_dst;
};

struct NormalisedWeights {
  int32_t best;  ///< the particle of largest log weight (lowest index of equals)
  double neff;   ///< from the exact fixed-point sums
};

/// fn(blk, lo, hi) for every block of the m particles (particles [lo, hi)), blocks spread over
/// the pool.
template <typename Fn>
void for_each_block(WorkerPool& pool, const CloudBuffers& b, int32_t m, Fn fn) {
  auto body = [&](int32_t lo_blk, int32_t hi_blk) {
    for (int32_t blk = lo_blk; blk < hi_blk; ++blk) {
      const int32_t lo = blk * kWeightBlock;
      fn(blk, lo, lo + kWeightBlock < m ? lo + kWeightBlock : m);
    }
  };
  pool.for_ranges(b.block_count, body);
}

/// Log weights made relative to the largest (so they never drift out of range), the relative
/// weights exp(log_w) normalised into b.weights and their fixed-point values into b.fixed.
/// A cloud whose largest log weight is not finite (every one NaN or -inf, or one +inf: not
/// possible with finite inputs) restarts from equal weights rather than spread NaN.
template <typename P>
NormalisedWeights normalise_weights(P* particles, int32_t m, const CloudBuffers& b,
                                    WorkerPool& pool) {
  for_each_block(pool, b, m, [&](int32_t blk, int32_t lo, int32_t hi) {
    WeightBlock& bk = b.blocks[blk];
    // From -inf, so that a NaN log weight never becomes the maximum (its weight is then 0).
    bk.max_lw = -std::numeric_limits<float>::infinity();
    bk.argmax = lo;
    for (int32_t i = lo; i < hi; ++i) {
      if (particles[i].log_w > bk.max_lw) {
        bk.max_lw = particles[i].log_w;
        bk.argmax = i;
      }
    }
  });
  float max_lw = b.blocks[0].max_lw;
  int32_t best = b.blocks[0].argmax;
  for (int32_t blk = 1; blk < b.block_count; ++blk) {
    if (b.blocks[blk].max_lw > max_lw) {
      max_lw = b.blocks[blk].max_lw;
      best = b.blocks[blk].argmax;
    }
  }
  if (!std::isfinite(max_lw)) {
    for (int32_t i = 0; i < m; ++i) particles[i].log_w = 0.0f;
    max_lw = 0.0f;
    best = 0;
  }
  const int32_t frac_bits = weight_fixed_bits(m);
  for_each_block(pool, b, m, [&](int32_t blk, int32_t lo, int32_t hi) {
    double sum = 0.0;
    uint64_t sum_q = 0;
    U128 sum_q2{0, 0};
    for (int32_t i = lo; i < hi; ++i) {
      particles[i].log_w -= max_lw;
      const double w = relative_weight(particles[i].log_w);
      const uint64_t q = weight_to_fixed(w, frac_bits);
      b.weights[i] = w;
      b.fixed[i] = q;
      sum += w;
      sum_q += q;
      sum_q2 = u128_add(sum_q2, u128_mul(q, q));
    }
    b.blocks[blk].sum_w = sum;
    b.blocks[blk].sum_q = sum_q;
    b.blocks[blk].sum_q2 = sum_q2;
  });
  double total = 0.0;
  uint64_t total_q = 0;
  U128 total_q2{0, 0};
  for (int32_t blk = 0; blk < b.block_count; ++blk) {
    total += b.blocks[blk].sum_w;
    total_q += b.blocks[blk].sum_q;
    total_q2 = u128_add(total_q2, b.blocks[blk].sum_q2);
  }
  const double inv_total = 1.0 / total;
  auto norm = [&](int32_t lo, int32_t hi) {
    for (int32_t i = lo; i < hi; ++i) b.weights[i] *= inv_total;
  };
  pool.for_ranges(m, norm);
  return NormalisedWeights{best, neff_from_fixed(total_q, total_q2)};
}

/// The weighted mean pose and covariance of the cloud into out->pose and out->cov. The heading
/// mean is on the circle: the weighted mean of wrapped offsets from the heading of particle
/// `ref_index` (exact for clouds narrower than pi; no sin/cos per particle).
template <typename P>
void weighted_pose(const P* particles, int32_t m, int32_t ref_index, const CloudBuffers& b,
                   WorkerPool& pool, Estimate* out) {
  const float ref = particles[ref_index].pose.theta_rad;
  const double* weights = b.weights;
  for_each_block(pool, b, m, [&](int32_t blk, int32_t lo, int32_t hi) {
    double sx = 0.0, sy = 0.0, st = 0.0;
    for (int32_t i = lo; i < hi; ++i) {
      const double w = weights[i];
      sx += w * particles[i].pose.x_m;
      sy += w * particles[i].pose.y_m;
      st += w * wrap_angle(particles[i].pose.theta_rad - ref);
    }
    b.blocks[blk].sx = sx;
    b.blocks[blk].sy = sy;
    b.blocks[blk].st = st;
  });
  double mx = 0.0, my = 0.0, mt = 0.0;
  for (int32_t blk = 0; blk < b.block_count; ++blk) {
    mx += b.blocks[blk].sx;
    my += b.blocks[blk].sy;
    mt += b.blocks[blk].st;
  }
  const double mean_theta = wrap_angle(static_cast<double>(ref) + mt);
  for_each_block(pool, b, m, [&](int32_t blk, int32_t lo, int32_t hi) {
    WeightBlock& bk = b.blocks[blk];
    bk.cxx = bk.cxy = bk.cxt = bk.cyy = bk.cyt = bk.ctt = 0.0;
    for (int32_t i = lo; i < hi; ++i) {
      const double w = weights[i];
      const double dx = particles[i].pose.x_m - mx;
      const double dy = particles[i].pose.y_m - my;
      const double dt = wrap_angle(static_cast<double>(particles[i].pose.theta_rad) - mean_theta);
      bk.cxx += w * dx * dx;
      bk.cxy += w * dx * dy;
      bk.cxt += w * dx * dt;
      bk.cyy += w * dy * dy;
      bk.cyt += w * dy * dt;
      bk.ctt += w * dt * dt;
    }
  });
  double c[6] = {0, 0, 0, 0, 0, 0};
  for (int32_t blk = 0; blk < b.block_count; ++blk) {
    c[0] += b.blocks[blk].cxx;
    c[1] += b.blocks[blk].cxy;
    c[2] += b.blocks[blk].cxt;
    c[3] += b.blocks[blk].cyy;
    c[4] += b.blocks[blk].cyt;
    c[5] += b.blocks[blk].ctt;
  }
  out->pose.x_m = static_cast<float>(mx);
  out->pose.y_m = static_cast<float>(my);
  out->pose.theta_rad = static_cast<float>(mean_theta);
  out->cov[0][0] = c[0];
  out->cov[0][1] = out->cov[1][0] = c[1];
  out->cov[0][2] = out->cov[2][0] = c[2];
  out->cov[1][1] = c[3];
  out->cov[1][2] = out->cov[2][1] = c[4];
  out->cov[2][2] = c[5];
}

/// Systematic resampling's copies per particle (key {seed, step, 0, kResample}) from the
/// fixed-point weights in b.fixed, which become their inclusive CDF; into b.copy_count.
inline void systematic_copy_counts(int32_t m, uint64_t seed, uint64_t step, const CloudBuffers& b) {
  uint64_t* cdf = b.fixed;
  const uint64_t total = fixed_cdf(cdf, m, cdf);
  const RngKey key{seed, step, 0u, RngStream::kResample};
  const r123::Philox4x32::ctr_type r = rng_block(key, 0);
  systematic_counts(cdf, m, systematic_grid(total, m, r.v[0], r.v[1]), b.copy_count);
}

/// The resampling of b.copy_count in place: a particle drawn at least once keeps its slot, its
/// extra copies go to the slots of particles drawn zero times (sources are never destinations,
/// so the copies run in parallel, and only M - distinct survivors particles move). Then every
/// log weight is 0 and every weight 1/m. ancestors (may be null): each slot's source. *best: the
/// best particle, 0 if it lost its slot (systematic resampling keeps any particle of weight at
/// least 1/M, and the best has that).
template <typename P>
void apply_copies(P* particles, int32_t m, const CloudBuffers& b, int32_t* ancestors,
                  WorkerPool& pool, int32_t* best) {
  const int32_t copies = resample_copy_plan(b.copy_count, m, b.copy_src, b.copy_dst, ancestors);
  auto copy = [&](int32_t lo, int32_t hi) {
    for (int32_t i = lo; i < hi; ++i) particles[b.copy_dst[i]] = particles[b.copy_src[i]];
  };
  pool.for_ranges(copies, copy);
  const double w0 = 1.0 / m;
  auto reset_w = [&](int32_t lo, int32_t hi) {
    for (int32_t i = lo; i < hi; ++i) {
      particles[i].log_w = 0.0f;
      b.weights[i] = w0;
    }
  };
  pool.for_ranges(m, reset_w);
  if (b.copy_count[*best] == 0) *best = 0;
}

}  // namespace poleslam::estimator
