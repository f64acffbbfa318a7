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
// The same holds for every other function the per-particle maths and the weights need from libm
// (arc cosine, two-argument arc tangent, double logarithm and exponential): with these the CPU
// and CUDA backends compute every particle, weight and resampling draw with the same bits.
//
// Accuracy (tests/estimator/test_fast_math.cpp checks it against double precision):
// ps_sincos within 2.5e-7 absolute for |x| <= 1000 rad; ps_sincos_turns within 2.5e-7 absolute;
// ps_log within 3e-7 relative (or 1e-7 absolute near 1) for positive normal finite floats;
// ps_acos within 2.5e-7 absolute on [-1, 1]; ps_atan2 within 3e-7 absolute; ps_log_d and
// ps_exp_d within 4 ulp (1e-15 relative) of log and exp.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>

#include "estimator/hd.hpp"
#include "units/angle.hpp"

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

PS_HD_INLINE int64_t double_to_bits(double x) {
#if defined(__CUDA_ARCH__)
  return __double_as_longlong(x);
#else
  int64_t i;
  std::memcpy(&i, &x, sizeof i);
  return i;
#endif
}

PS_HD_INLINE double bits_to_double(int64_t i) {
#if defined(__CUDA_ARCH__)
  return __longlong_as_double(i);
#else
  double x;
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
  sincos_kernel(units::kTwoPiF * f, &ks, &kc);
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

/// Arc sine of x in [-0.5, 0.5] (helper of ps_acos): x + x z P(z), z = x^2, with P the series'
/// first ten terms (truncation below 1e-8 relative).
PS_HD_INLINE float asin_kernel(float x) {
  const float z = x * x;
  float p = 0.008390335809616815f;
  p = p * z + 0.009761609529194078f;
  p = p * z + 0.011551800896139705f;
  p = p * z + 0.01396484375f;
  p = p * z + 0.017352764423076924f;
  p = p * z + 0.022372159090909092f;
  p = p * z + 0.030381944444444444f;
  p = p * z + 0.044642857142857144f;
  p = p * z + 0.075f;
  p = p * z + 0.16666666666666666f;
  return x + x * (z * p);
}

/// Arc cosine [rad] of x in [-1, 1] (the caller clamps; outside, the result is NaN). Near +-1 the
/// half-angle identity acos x = 2 asin(sqrt((1 - x) / 2)) keeps the relative accuracy of small
/// angles (thesis weights take acos of cosines near 1).
PS_HD_INLINE float ps_acos(float x) {
  // pi/2 and pi as a float plus the (negative) remainder.
  constexpr float kPio2Hi = units::kHalfPiF;
  constexpr float kPio2Lo = -4.37113883e-08f;
  constexpr float kPiHi = units::kPiF;
  constexpr float kPiLo = -8.74227766e-08f;
  if (fabsf(x) <= 0.5f) return kPio2Hi - (asin_kernel(x) - kPio2Lo);
  const float s = sqrtf(0.5f * (1.0f - fabsf(x)));  // 1 - |x| is exact here
  const float a = 2.0f * asin_kernel(s);
  return x > 0.0f ? a : kPiHi - (a - kPiLo);
}

/// atan(t) for |t| <= tan(pi/8): the alternating series to t^17 (error below 1e-8 relative).
PS_HD_INLINE float atan_kernel(float t) {
  const float z = t * t;
  float p = 1.0f / 17.0f;
  p = p * z - 1.0f / 15.0f;
  p = p * z + 1.0f / 13.0f;
  p = p * z - 1.0f / 11.0f;
  p = p * z + 1.0f / 9.0f;
  p = p * z - 1.0f / 7.0f;
  p = p * z + 1.0f / 5.0f;
  p = p * z - 1.0f / 3.0f;
  return t + t * (z * p);
}

/// Angle of (x, y) [rad] in [-pi, pi], as atan2f for finite arguments (0 for (0, 0); the sign
/// of a zero y is not kept). The ratio of the smaller to the larger component is reduced once
/// more by pi/4 when above tan(pi/8).
PS_HD_INLINE float ps_atan2(float y, float x) {
  constexpr float kPio2F = units::kHalfPiF;
  constexpr float kPio4F = units::kQuarterPiF;
  constexpr float kPiF = units::kPiF;
  const float ax = fabsf(x);
  const float ay = fabsf(y);
  const float hi = ax > ay ? ax : ay;
  const float lo = ax > ay ? ay : ax;
  if (!(hi > 0.0f)) return (hi == 0.0f) ? 0.0f : x + y;  // (0, 0), or NaN in, NaN out
  const float a = lo / hi;                               // [0, 1]
  const bool reduce = a > 0.414213562f;
  const float t = reduce ? (a - 1.0f) / (a + 1.0f) : a;
  float r = atan_kernel(t) + (reduce ? kPio4F : 0.0f);
  r = ay > ax ? kPio2F - r : r;
  r = x < 0.0f ? kPiF - r : r;
  return y < 0.0f ? -r : r;
}

/// Natural logarithm of a double: 0 -> -inf, +inf -> +inf, negative or NaN -> NaN. x = m 2^e
/// with m in [sqrt(1/2), sqrt(2)); log m = 2 atanh(s), s = (m - 1) / (m + 1), |s| <= 0.172, by
/// its series to s^21 (truncation below 1e-17 relative).
PS_HD_INLINE double ps_log_d(double x) {
  if (!(x > 0.0)) {  // 0 -> -inf; negative or NaN -> NaN
    return bits_to_double(x == 0.0 ? int64_t(0xfff0000000000000ull) : 0x7ff8000000000000LL);
  }
  if (x - x != 0.0) return x;  // +inf
  int64_t bits = double_to_bits(x);
  int32_t e = 0;
  if (bits < (int64_t{1} << 52)) {                   // subnormal: scale into the normal range first
    bits = double_to_bits(x * 18014398509481984.0);  // 2^54
    e = -54;
  }
  e += static_cast<int32_t>(bits >> 52) - 1023;
  double m = bits_to_double((bits & 0x000fffffffffffffLL) | 0x3ff0000000000000LL);  // [1, 2)
  const bool high = m > 1.4142135623730951;
  m = high ? 0.5 * m : m;
  e += high ? 1 : 0;
  const double s = (m - 1.0) / (m + 1.0);
  const double z = s * s;
  double p = 1.0 / 21.0;
  p = p * z + 1.0 / 19.0;
  p = p * z + 1.0 / 17.0;
  p = p * z + 1.0 / 15.0;
  p = p * z + 1.0 / 13.0;
  p = p * z + 1.0 / 11.0;
  p = p * z + 1.0 / 9.0;
  p = p * z + 1.0 / 7.0;
  p = p * z + 1.0 / 5.0;
  p = p * z + 1.0 / 3.0;
  const double lm = 2.0 * s + 2.0 * s * (z * p);
  // ln 2 in two parts (fdlibm's split): e times the first, 32 significant bits, is exact.
  const double ef = static_cast<double>(e);
  return ef * 6.93147180369123816490e-01 + (ef * 1.90821492927058770002e-10 + lm);
}

/// e^x for x <= 709 (relative log weights: x <= 0); 0 below -708 and for NaN, so a weight is
/// never NaN or subnormal. x = k ln 2 + r, |r| <= ln 2 / 2, e^r by its Taylor series to r^13
/// (truncation below 5e-18 relative), times 2^k built from its bits.
PS_HD_INLINE double ps_exp_d(double x) {
  if (!(x >= -708.0)) return 0.0;
  if (x > 709.0) return bits_to_double(0x7ff0000000000000LL);  // +inf
  // k = nearest integer to x / ln 2: adding 1.5 2^52 rounds to an integer (its low bits are k).
  const double shifted = x * 1.4426950408889634 + 6755399441055744.0;
  const double kf = shifted - 6755399441055744.0;
  const double r = (x - kf * 6.93147180369123816490e-01) - kf * 1.90821492927058770002e-10;
  double p = 1.6059043836821613e-10;  // 1/13!
  p = p * r + 2.08767569878681e-09;
  p = p * r + 2.505210838544172e-08;
  p = p * r + 2.755731922398589e-07;
  p = p * r + 2.7557319223985893e-06;
  p = p * r + 2.48015873015873e-05;
  p = p * r + 0.0001984126984126984;
  p = p * r + 0.001388888888888889;
  p = p * r + 0.008333333333333333;
  p = p * r + 0.041666666666666664;
  p = p * r + 0.16666666666666666;
  p = p * r + 0.5;
  p = p * r + 1.0;
  p = p * r + 1.0;
  const int64_t k = static_cast<int64_t>(kf);  // in [-1021, 1023]
  return p * bits_to_double((k + 1023) << 52);
}

}  // namespace poleslam::estimator
