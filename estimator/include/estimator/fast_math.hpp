// estimator/fast_math.hpp: sine, cosine and logarithm for the per-particle maths, as inline
// polynomials in plain float arithmetic.
//
// Why not the C library: glibc's sincosf and logf are calls, so the compiler cannot vectorise a
// loop that uses them (the motion step used three per particle: two for the Box-Muller noise,
// one for the arc), and CUDA's versions round differently in the last bit, so the two backends
// drew slightly different noise. These functions are written once for host and device from
// additions, multiplications and one division, with no fused multiply-add (-ffp-contract=off,
// --fmad=false), so they vectorise on the CPU and give the same bits on the GPU.
//
// Accuracy (tests/estimator/test_fast_math.cpp checks it against double precision):
// ps_sincos within 2.5e-7 absolute for |x| <= 1000 rad; ps_sincos_turns within 2.5e-7 absolute;
// ps_log within 3e-7 relative (or 1e-7 absolute near 1) for positive normal finite floats.
#pragma once

#include <cstdint>
#include <cstring>

#include "estimator/hd.hpp"

namespace poleslam::estimator {

PS_HD_INLINE int32_t float_to_bits(float x) {
#if defined(__CUDA_ARCH__)
  return __float_as_int(x);
#else
  int32_t i;
  std::memcpy(&i, &x, sizeof i);
  return i;
#endif
}

PS_HD_INLINE float bits_to_float(int32_t i) {
#if defined(__CUDA_ARCH__)
  return __int_as_float(i);
#else
  float x;
  std::memcpy(&x, &i, sizeof x);
  return x;
#endif
}

/// sin and cos of r in [-pi/4, pi/4]: Taylor series to r^9 and r^10 (truncation below 2e-9),
/// evaluated in Estrin's form: the filter's update waits on this result, so the dependency
/// chain, not the operation count, sets its cost.
PS_HD_INLINE void sincos_kernel(float r, float* s, float* c) {
  const float r2 = r * r;
  const float r3 = r2 * r;
  const float r4 = r2 * r2;
  const float sa = -1.0f / 6.0f + r2 * (1.0f / 120.0f);
  const float sb = -1.0f / 5040.0f + r2 * (1.0f / 362880.0f);
  *s = r + r3 * (sa + r4 * sb);
  const float ca = 1.0f / 24.0f + r2 * (-1.0f / 720.0f);
  const float cb = 1.0f / 40320.0f + r2 * (-1.0f / 3628800.0f);
  *c = (1.0f - 0.5f * r2) + r4 * (ca + r4 * cb);
}

/// From the kernel's (s, c) of the reduced argument to sin and cos of r + quadrant * pi/2.
PS_HD_INLINE void sincos_quadrant(int32_t quadrant, float s, float c, float* sin_out,
                                  float* cos_out) {
  const int32_t q = quadrant & 3;
  const float sq = (q & 1) ? c : s;  // sin: s, c, -s, -c
  const float cq = (q & 1) ? s : c;  // cos: c, -s, -c, s
  *sin_out = (q & 2) ? -sq : sq;
  *cos_out = ((q + 1) & 2) ? -cq : cq;
}

/// sin and cos of x [rad], |x| <= 1000 (angles, headings). Branch-free: q, the nearest integer
/// to x 2/pi, comes from adding and subtracting 1.5 2^23 (rounds to nearest; its low bits are
/// q's), and q pi/2 is subtracted in two parts, the first with 12 significant bits so that q
/// times it is exact (Cody and Waite's reduction).
PS_HD_INLINE void ps_sincos(float x, float* s, float* c) {
  const float shifted = x * 0.636619746685028f + 12582912.0f;  // 2/pi, 1.5 2^23
  const float qf = shifted - 12582912.0f;
  const float r = (x - qf * 1.57080078125f) - qf * -4.454454938240815e-06f;
  float ks;
  float kc;
  sincos_kernel(r, &ks, &kc);
  sincos_quadrant(float_to_bits(shifted), ks, kc, s, c);
}

/// sin and cos of 2 pi u for u in [0, 1] (turns): the reduction is exact here, since u minus a
/// quarter is representable for every float u in that range.
PS_HD_INLINE void ps_sincos_turns(float u, float* s, float* c) {
  const int32_t q = static_cast<int32_t>(4.0f * u + 0.5f);
  const float f = u - 0.25f * static_cast<float>(q);  // [-1/8, 1/8], exact
  float ks;
  float kc;
  sincos_kernel(6.28318530717958647692f * f, &ks, &kc);
  sincos_quadrant(q, ks, kc, s, c);
}

/// Natural logarithm of a positive, normal, finite x (no checks: the callers' inputs are
/// uniforms in (0, 1) and similar). x = m 2^e with m in [sqrt(1/2), sqrt(2)); log m =
/// 2 atanh(s) with s = (m - 1) / (m + 1), |s| <= 0.172, by its series to s^9.
PS_HD_INLINE float ps_log(float x) {
  const int32_t bits = float_to_bits(x);
  int32_t e = ((bits >> 23) & 0xff) - 127;
  float m = bits_to_float((bits & 0x007fffff) | 0x3f800000);  // [1, 2)
  const bool high = m > 1.41421353816986f;
  m = high ? 0.5f * m : m;
  e += high ? 1 : 0;
  const float s = (m - 1.0f) / (m + 1.0f);
  const float s2 = s * s;
  const float p =
      2.0f * s *
      (1.0f + s2 * (1.0f / 3.0f + s2 * (1.0f / 5.0f + s2 * (1.0f / 7.0f + s2 * (1.0f / 9.0f)))));
  const float ef = static_cast<float>(e);
  // ln 2 in two parts; the first has 9 significant bits, so e times it is exact.
  return (ef * -2.1219444170128554e-04f + p) + ef * 0.693359375f;
}

}  // namespace poleslam::estimator
