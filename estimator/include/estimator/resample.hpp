// estimator/resample.hpp: resampling on fixed-point weights, shared by every backend.
//
// Why fixed point: a resampling decision compares positions with a running sum of weights. A sum
// of doubles depends on the order of its additions, so a GPU (which adds in a tree) and the CPU
// (which adds in blocks) would disagree near a boundary. Weights as 64-bit integers sum exactly in
// any order, so every backend draws the same ancestors from the same weights, bit for bit, and the
// sums stay exact (unbiased) at a million particles, where a float scan is not.
//
// The weights: e_i = ps_exp_d(log_w_i - max log_w) in (0, 1], as integers
// q_i = floor(e_i 2^F) with F = weight_fixed_bits(m) = 62 - ceil(log2 m), so that the total
// Q = sum q_i stays below 2^62. Weights below 2^-F of the best one become 0 (such a particle is
// never drawn: at most m 2^-F = 2^-40 of the probability mass at the largest particle count).
//
// The schemes (both give copies per particle, which backends turn into in-place copies):
// - systematic (fastslam1): m positions P_k = offset + floor(k Q / m), the offset uniform in
//   [0, floor(Q / m)); particle s gets the positions in [C_{s-1}, C_s), C the inclusive prefix
//   sum of q;
// - multinomial (thesis section 3.5): m independent draws d_k uniform in [0, Q) (64 random bits
//   scaled), each taking the first s with C_s > d_k. This is the particle the thesis's
//   cumulative-weight tree descent selects (exact sums give the same comparisons).
#pragma once

#include <cstdint>

#include "estimator/fast_math.hpp"
#include "estimator/hd.hpp"

namespace poleslam::estimator {

/// A 128-bit unsigned integer (sums of squared fixed-point weights), portable to host and device.
struct U128 {
  uint64_t hi;
  uint64_t lo;
};

PS_HD_INLINE U128 u128_add(const U128& a, const U128& b) {
  U128 r;
  r.lo = a.lo + b.lo;
  r.hi = a.hi + b.hi + (r.lo < a.lo ? 1u : 0u);
  return r;
}

/// The full 128-bit product a b (schoolbook over 32-bit halves: exact on any platform).
PS_HD_INLINE U128 u128_mul(uint64_t a, uint64_t b) {
  const uint64_t a0 = a & 0xffffffffu;
  const uint64_t a1 = a >> 32;
  const uint64_t b0 = b & 0xffffffffu;
  const uint64_t b1 = b >> 32;
  const uint64_t p00 = a0 * b0;
  const uint64_t p01 = a0 * b1;
  const uint64_t p10 = a1 * b0;
  const uint64_t p11 = a1 * b1;
  const uint64_t mid = (p00 >> 32) + (p01 & 0xffffffffu) + (p10 & 0xffffffffu);
  U128 r;
  r.lo = (mid << 32) | (p00 & 0xffffffffu);
  r.hi = p11 + (p01 >> 32) + (p10 >> 32) + (mid >> 32);
  return r;
}

/// floor(a b / 2^64).
PS_HD_INLINE uint64_t mulhi_u64(uint64_t a, uint64_t b) {
  return u128_mul(a, b).hi;
}

/// The value as a double: hi 2^64 + lo with two roundings, the same bits everywhere.
PS_HD_INLINE double u128_to_double(const U128& x) {
  return static_cast<double>(x.hi) * 18446744073709551616.0 + static_cast<double>(x.lo);
}

/// Smallest c with 2^c >= n (n >= 1).
PS_HD_INLINE int32_t ceil_log2(int32_t n) {
  int32_t c = 0;
  while ((int64_t{1} << c) < n) ++c;
  return c;
}

/// F: fraction bits of the fixed-point weights of m particles (m <= 2^22 gives F >= 40).
PS_HD_INLINE int32_t weight_fixed_bits(int32_t m) {
  return 62 - ceil_log2(m);
}

/// The relative weight e = exp(lw_rel) of a log weight already relative to the maximum (<= 0);
/// 0 for NaN and below -708 (ps_exp_d).
PS_HD_INLINE double relative_weight(float lw_rel) {
  return ps_exp_d(static_cast<double>(lw_rel));
}

/// q = floor(e 2^F) for e in [0, 1] (above 1 counts as 1; NaN and negatives as 0).
PS_HD_INLINE uint64_t weight_to_fixed(double e, int32_t frac_bits) {
  const double one = bits_to_double(static_cast<int64_t>(1023 + frac_bits) << 52);  // 2^F
  const double scaled = e * one;  // exact: a power of two
  return scaled >= 0.0 ? static_cast<uint64_t>(scaled < one ? scaled : one) : 0u;
}

/// Neff = Q^2 / sum q_i^2 (1 / sum of squared normalised weights); 0 when Q is 0.
PS_HD_INLINE double neff_from_fixed(uint64_t total, const U128& sum_sq) {
  const double t = static_cast<double>(total);
  const double s2 = u128_to_double(sum_sq);
  return s2 > 0.0 ? (t * t) / s2 : 0.0;
}

/// The m systematic positions over an integer CDF of total Q > 0: P_k = offset + k stride +
/// floor(k rem / m) = offset + floor(k Q / m), all below Q and non-decreasing in k.
struct SystematicGrid {
  uint64_t total;
  uint64_t stride;  ///< floor(Q / m)
  uint64_t rem;     ///< Q mod m
  uint64_t offset;  ///< floor(r stride / 2^64) for 64 random bits r
  int32_t m;
};

/// The grid for total Q and m positions; `hi`, `lo`: the random words (rng_block words 0, 1).
PS_HD_INLINE SystematicGrid systematic_grid(uint64_t total, int32_t m, uint32_t hi, uint32_t lo) {
  SystematicGrid g;
  g.total = total;
  g.m = m;
  g.stride = total / static_cast<uint64_t>(m);
  g.rem = total % static_cast<uint64_t>(m);
  g.offset = mulhi_u64((static_cast<uint64_t>(hi) << 32) | lo, g.stride);
  return g;
}

PS_HD_INLINE uint64_t systematic_position(const SystematicGrid& g, int32_t k) {
  const uint64_t uk = static_cast<uint64_t>(k);
  return g.offset + uk * g.stride + (uk * g.rem) / static_cast<uint64_t>(g.m);
}

/// How many positions lie below c: the first k with P_k >= c (m if none). From a guess in double
/// arithmetic stepped to the exact answer (the steps compare exact integers, so the result does
/// not depend on the guess).
PS_HD_INLINE int32_t systematic_positions_below(const SystematicGrid& g, uint64_t c) {
  if (c <= g.offset) return 0;
  const double guess =
      static_cast<double>(c - g.offset) * static_cast<double>(g.m) / static_cast<double>(g.total);
  int32_t k =
      guess <= 0.0 ? 0 : (guess >= static_cast<double>(g.m) ? g.m : static_cast<int32_t>(guess));
  while (k > 0 && systematic_position(g, k - 1) >= c) --k;
  while (k < g.m && systematic_position(g, k) < c) ++k;
  return k;
}

/// Draw d in [0, Q) for the multinomial scheme from 64 random bits (rng_block words 0, 1).
PS_HD_INLINE uint64_t multinomial_draw(uint64_t total, uint32_t hi, uint32_t lo) {
  return mulhi_u64((static_cast<uint64_t>(hi) << 32) | lo, total);
}

/// The first s in [0, m) with cdf(s) > d, for a non-decreasing cdf with cdf(m - 1) > d (binary
/// search). `Cdf` is any callable int32_t -> uint64_t (a backend may store the CDF in pieces).
template <typename Cdf>
PS_HD_INLINE int32_t cdf_search(const Cdf& cdf, int32_t m, uint64_t d) {
  int32_t lo = 0;
  int32_t hi = m - 1;
  while (lo < hi) {
    const int32_t mid = lo + ((hi - lo) >> 1);
    if (cdf(mid) > d) {
      hi = mid;
    } else {
      lo = mid + 1;
    }
  }
  return lo;
}

/// Inclusive prefix sums of q[0..m) into cdf. @return the total Q.
uint64_t fixed_cdf(const uint64_t* q, int32_t m, uint64_t* cdf);

/// Systematic copies per particle: count_out[s] = positions in [cdf[s-1], cdf[s]).
void systematic_counts(const uint64_t* cdf, int32_t m, const SystematicGrid& g, int32_t* count_out);

/// The in-place copy plan of `count` (copies per particle, summing to m): a particle drawn at
/// least once keeps its slot; the extra copies, in increasing source order, go to the slots of the
/// particles drawn zero times, in increasing slot order. Writes the (src, dst) pairs of the
/// copies; @return how many (the number of zero counts). Sources are never destinations, so
/// the copies can run in any order. `ancestor` (optional, m entries): the source of every slot
/// after the copies (itself for survivors).
int32_t resample_copy_plan(const int32_t* count, int32_t m, int32_t* src_out, int32_t* dst_out,
                           int32_t* ancestor);

}  // namespace poleslam::estimator
