#include "estimator/resample.hpp"

#include <cmath>

namespace poleslam::estimator {

double normalize_log_weights(const float* log_w, int32_t n, double* w_out) {
  float max_lw = log_w[0];
  for (int32_t i = 1; i < n; ++i) {
    if (log_w[i] > max_lw) max_lw = log_w[i];
  }
  double sum = 0.0;
  for (int32_t i = 0; i < n; ++i) {
    const double w = std::exp(static_cast<double>(log_w[i]) - static_cast<double>(max_lw));
    w_out[i] = w;
    sum += w;
  }
  double sum_sq = 0.0;
  const double inv = 1.0 / sum;  // sum >= 1: the max particle contributes exp(0)
  for (int32_t i = 0; i < n; ++i) {
    w_out[i] *= inv;
    sum_sq += w_out[i] * w_out[i];
  }
  return 1.0 / sum_sq;
}

void resample_systematic(const double* w, int32_t n, double u0, int32_t* idx_out) {
  // A merge of the positions (i + u0) / n with the running sum of the weights, one step per
  // iteration: either the position is below the sum (emit it) or the sum moves on. Selects
  // instead of the nested loop's branches, which mispredicted at every particle boundary;
  // the comparisons and the summation order are those of the nested loop, so are the results.
  double cdf = w[0];
  int32_t src = 0;
  int32_t i = 0;
  const double step = 1.0 / static_cast<double>(n);
  while (i < n) {
    const double pos = (static_cast<double>(i) + u0) * step;
    const bool advance = (pos >= cdf) & (src < n - 1);
    idx_out[i] = src;  // rewritten when the sum moves on first
    const int32_t next = src + 1 < n ? src + 1 : src;
    cdf += advance ? w[next] : 0.0;  // cdf > 0: adding 0.0 changes nothing
    src += advance ? 1 : 0;
    i += advance ? 0 : 1;
  }
}

void resample_systematic_counts(const double* w, int32_t n, double u0, int32_t* count_out) {
  const double step = 1.0 / static_cast<double>(n);
  auto pos = [&](int32_t i) { return (static_cast<double>(i) + u0) * step; };
  // resample_systematic gives position i to the first s with pos(i) < cdf(s) (the last particle
  // takes the rest), so the positions of s are [k(s-1), k(s)) with k(s) = the first i with
  // pos(i) >= cdf(s). cdf is summed in the same order as there, so it has the same bits.
  double cdf = 0.0;
  int32_t prev = 0;
  for (int32_t s = 0; s + 1 < n; ++s) {
    cdf += w[s];
    const double guess = std::ceil(cdf * static_cast<double>(n) - u0);
    int32_t k =
        guess <= 0.0 ? 0 : (guess >= static_cast<double>(n) ? n : static_cast<int32_t>(guess));
    // The guess rounds differently from pos(): step to the exact boundary (rarely more than one).
    while (k > prev && pos(k - 1) >= cdf) --k;
    while (k < n && pos(k) < cdf) ++k;
    count_out[s] = k - prev;
    prev = k;
  }
  count_out[n - 1] = n - prev;
}

void build_sum_tree(const double* w, int32_t n, int32_t n2, double* tree) {
  for (int32_t i = 0; i < n2; ++i) tree[n2 - 1 + i] = (i < n) ? w[i] : 0.0;
  for (int32_t node = n2 - 2; node >= 0; --node) {
    tree[node] = tree[2 * node + 1] + tree[2 * node + 2];
  }
}

}  // namespace poleslam::estimator
