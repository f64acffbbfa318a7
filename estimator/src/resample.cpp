#include "estimator/resample.hpp"

namespace poleslam::estimator {

uint64_t fixed_cdf(const uint64_t* q, int32_t m, uint64_t* cdf) {
  uint64_t sum = 0;
  for (int32_t i = 0; i < m; ++i) cdf[i] = (sum += q[i]);
  return sum;
}

void systematic_counts(const uint64_t* cdf, int32_t m, const SystematicGrid& g,
                       int32_t* count_out) {
  int32_t prev = 0;
  for (int32_t s = 0; s < m; ++s) {
    const int32_t k = systematic_positions_below(g, cdf[s]);
    count_out[s] = k - prev;
    prev = k;
  }
}

int32_t resample_copy_plan(const int32_t* count, int32_t m, int32_t* src_out, int32_t* dst_out,
                           int32_t* ancestor) {
  int32_t copies = 0;
  int32_t hole = 0;
  for (int32_t src = 0; src < m; ++src) {
    for (int32_t c = 1; c < count[src]; ++c) {
      while (count[hole] != 0) ++hole;  // terminates: #holes == #extra copies
      src_out[copies] = src;
      dst_out[copies] = hole;
      ++copies;
      ++hole;
    }
  }
  if (ancestor != nullptr) {
    for (int32_t i = 0; i < m; ++i) ancestor[i] = i;
    for (int32_t c = 0; c < copies; ++c) ancestor[dst_out[c]] = src_out[c];
  }
  return copies;
}

}  // namespace poleslam::estimator
