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
  double cdf = w[0];
  int32_t src = 0;
  const double step = 1.0 / static_cast<double>(n);
  for (int32_t i = 0; i < n; ++i) {
    const double pos = (static_cast<double>(i) + u0) * step;
    while (pos >= cdf && src < n - 1) {
      ++src;
      cdf += w[src];
    }
    idx_out[i] = src;
  }
}

void build_sum_tree(const double* w, int32_t n, int32_t n2, double* tree) {
  for (int32_t i = 0; i < n2; ++i) tree[n2 - 1 + i] = (i < n) ? w[i] : 0.0;
  for (int32_t node = n2 - 2; node >= 0; --node) {
    tree[node] = tree[2 * node + 1] + tree[2 * node + 2];
  }
}

}  // namespace poleslam::estimator
