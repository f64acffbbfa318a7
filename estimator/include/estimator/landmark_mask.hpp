// estimator/landmark_mask.hpp: sets of a particle's landmark slots as 64-bit masks.
//
// Why: the association visits the few landmarks near each observation. Finding them with one
// vector comparison per four landmarks and then walking the set bits costs a fraction of a
// per-landmark branch (measured: the branchy scan was a quarter of the fastslam1 update), and a
// mask keeps GPU threads out of local-memory flag arrays.
#pragma once

#include <cstdint>

#include "estimator/capacity.hpp"
#include "estimator/hd.hpp"

#if defined(__SSE2__) && !defined(__CUDACC__)
#include <emmintrin.h>
#define POLESLAM_MASK_SSE2 1
#endif

namespace poleslam::estimator {

using LandmarkMask = uint64_t;

static_assert(kMaxLandmarks <= 64, "landmark sets are 64-bit masks: at most 64 slots");

/// Slots one vector step of near_mask and flags_mask covers. Four (SSE2) also where the
/// update is built for AVX2: 8-wide steps measured slower for 20 slots (three steps of 8 did
/// worse than five of 4 on the benchmark host).
constexpr int32_t kMaskGroup = 4;

/// Array length for per-landmark scratch arrays scanned kMaskGroup at a time.
constexpr int32_t kLandmarkLanes = (kMaxLandmarks + kMaskGroup - 1) / kMaskGroup * kMaskGroup;

/// n rounded up to whole vector steps: the scratch arrays hold padding up to here.
PS_HD_INLINE int32_t mask_padded(int32_t n) {
  return (n + kMaskGroup - 1) / kMaskGroup * kMaskGroup;
}

/// Coordinate for padding slots [n, mask_padded(n)): far enough that no test can pass, small
/// enough that its square stays finite.
constexpr float kFarPaddingM = 1.0e18f;

PS_HD_INLINE LandmarkMask mask_bit(int32_t k) {
  return LandmarkMask{1} << k;
}

/// Index of the lowest set bit; `m` must not be 0.
/// The mask after slot k is removed and the slots above it move down by one (what
/// particle_remove_landmark does to the arrays).
PS_HD_INLINE LandmarkMask mask_remove_slot(LandmarkMask m, int32_t k) {
  const LandmarkMask below = m & (mask_bit(k) - 1u);
  const LandmarkMask above = k + 1 < 64 ? (m >> (k + 1)) << k : 0u;
  return below | above;
}

PS_HD_INLINE int32_t mask_lowest(LandmarkMask m) {
#if defined(__CUDA_ARCH__)
  return __ffsll(static_cast<long long>(m)) - 1;
#else
  return __builtin_ctzll(m);
#endif
}

/// Index of the highest set bit; `m` must not be 0.
PS_HD_INLINE int32_t mask_highest(LandmarkMask m) {
#if defined(__CUDA_ARCH__)
  return 63 - __clzll(static_cast<long long>(m));
#else
  return 63 - __builtin_clzll(m);
#endif
}

/// The portable form of near_mask below (what the CUDA backend and non-x86 hosts run); exposed
/// so a test can compare the two.
PS_HD_INLINE LandmarkMask near_mask_scalar(const float* x, const float* y, const float* tol,
                                           int32_t n, float ox, float oy, float bound) {
  LandmarkMask m = 0;
  for (int32_t k = 0; k < n; ++k) {
    const float ex = x[k] - ox;
    const float ey = y[k] - oy;
    m |= static_cast<LandmarkMask>((ex * ex + ey * ey) <= bound + tol[k]) << k;
  }
  return m;
}

/// Slots k in [0, n) with (x[k]-ox)^2 + (y[k]-oy)^2 <= bound + tol[k].
///
/// The arrays are read up to mask_padded(n); the caller pads them with kFarPaddingM (x, y) and
/// 0 (tol). The vector paths evaluate exactly the scalar expression (same operations in the
/// same order, no contraction), so all give the same bits; tests/estimator checks it.
PS_HD_INLINE LandmarkMask near_mask(const float* x, const float* y, const float* tol, int32_t n,
                                    float ox, float oy, float bound) {
#if defined(POLESLAM_MASK_SSE2)
  LandmarkMask m = 0;
  const __m128 vox = _mm_set1_ps(ox);
  const __m128 voy = _mm_set1_ps(oy);
  const __m128 vb = _mm_set1_ps(bound);
  for (int32_t k = 0; k < n; k += 4) {
    const __m128 ex = _mm_sub_ps(_mm_loadu_ps(x + k), vox);
    const __m128 ey = _mm_sub_ps(_mm_loadu_ps(y + k), voy);
    const __m128 d = _mm_add_ps(_mm_mul_ps(ex, ex), _mm_mul_ps(ey, ey));
    const __m128 t = _mm_add_ps(vb, _mm_loadu_ps(tol + k));
    m |= static_cast<LandmarkMask>(_mm_movemask_ps(_mm_cmple_ps(d, t))) << k;
  }
  return n >= 64 ? m : (m & (mask_bit(n) - 1));
#else
  return near_mask_scalar(x, y, tol, n, ox, oy, bound);
#endif
}

/// The portable form of flags_mask below.
PS_HD_INLINE LandmarkMask flags_mask_scalar(const int32_t* flags, int32_t n) {
  LandmarkMask m = 0;
  for (int32_t k = 0; k < n; ++k) m |= static_cast<LandmarkMask>(flags[k] != 0) << k;
  return m;
}

/// Slots k in [0, n) whose flag is set; flags are 0 or -1 (all bits), as a vector comparison
/// writes them. The array is read up to mask_padded(n); the bits past n are cleared.
PS_HD_INLINE LandmarkMask flags_mask(const int32_t* flags, int32_t n) {
#if defined(POLESLAM_MASK_SSE2)
  LandmarkMask m = 0;
  for (int32_t k = 0; k < n; k += 4) {
    const __m128i f = _mm_loadu_si128(reinterpret_cast<const __m128i*>(flags + k));
    m |= static_cast<LandmarkMask>(_mm_movemask_ps(_mm_castsi128_ps(f))) << k;
  }
  return n >= 64 ? m : (m & (mask_bit(n) - 1));
#else
  return flags_mask_scalar(flags, n);
#endif
}

}  // namespace poleslam::estimator
