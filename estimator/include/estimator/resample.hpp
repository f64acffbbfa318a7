// estimator/resample.hpp: weight normalisation, Neff and the two resampling schemes.
//
// Sums run in double and in particle order on one thread, so the result is the same for any
// thread count (determinism contract, docs/determinism.md).
#pragma once

#include <cstdint>

#include "estimator/hd.hpp"

namespace poleslam::estimator {

/// Normalised weights from log weights (max subtracted first: no underflow for any spread).
/// @return Neff = 1 / sum(w^2); writes w_out[0..n).
double normalize_log_weights(const float* log_w, int32_t n, double* w_out);

/// Systematic resampling: one uniform u0 in [0,1), positions (i + u0)/n. Lowest variance of the
/// classic schemes and O(n). idx_out is non-decreasing.
void resample_systematic(const double* w, int32_t n, double u0, int32_t* idx_out);

/// The same draw as copies per particle: count_out[s] = how many idx_out entries are s (the
/// CPU backend needs only these). Each count comes from where the running weight sum falls
/// among the positions, found by arithmetic and confirmed with resample_systematic's own
/// comparisons, so the counts are exactly its histogram (tested) without its per-position
/// merge, whose loop-carried branch mispredicted at every particle.
void resample_systematic_counts(const double* w, int32_t n, double u0, int32_t* count_out);

/// Thesis section 3.5: a binary tree of partial weight sums (leaves = weights, padded to the
/// next power of two n2; node i has children 2i+1, 2i+2; tree[0] = total).
/// `tree` holds 2*n2 - 1 doubles.
void build_sum_tree(const double* w, int32_t n, int32_t n2, double* tree);

/// Leaf index whose cumulative interval contains u * tree[0] (u in [0,1)). O(log n).
/// Zero-weight leaves are never returned unless all weights are zero.
PS_HD_INLINE int32_t sum_tree_search(const double* tree, int32_t n2, double u) {
  double r = u * tree[0];
  int32_t node = 0;
  while (node < n2 - 1) {
    const int32_t left = 2 * node + 1;
    if (r < tree[left] || tree[left + 1] <= 0.0) {
      node = left;
    } else {
      r -= tree[left];
      node = left + 1;
    }
  }
  return node - (n2 - 1);
}

/// Smallest power of two >= n (n >= 1).
PS_HD_INLINE int32_t next_pow2(int32_t n) {
  int32_t p = 1;
  while (p < n) p <<= 1;
  return p;
}

}  // namespace poleslam::estimator
