// units/angle.hpp: the one set of angle constants and the one angle-wrapping function of the
// whole tree (host code, drivers, the estimator and its CUDA kernels). Header-only, no OS header.
//
// Double constants for host code; float ones (rounded once from the double value) for the
// estimator's single-precision maths, so that `x >= kPiF` compares against the same float
// everywhere.
#pragma once

#include <cmath>

#include "units/hd.hpp"

namespace poleslam::units {

constexpr double kPi = 3.14159265358979323846;
constexpr double kTwoPi = 2.0 * kPi;
constexpr double kHalfPi = 0.5 * kPi;
constexpr double kQuarterPi = 0.25 * kPi;
constexpr double kDegToRad = kPi / 180.0;
constexpr double kRadToDeg = 180.0 / kPi;

constexpr float kPiF = static_cast<float>(kPi);
constexpr float kTwoPiF = static_cast<float>(kTwoPi);
constexpr float kHalfPiF = static_cast<float>(kHalfPi);
constexpr float kQuarterPiF = static_cast<float>(kQuarterPi);
constexpr float kDegToRadF = static_cast<float>(kDegToRad);

/// Wraps to (-pi, pi]. Uses floor, not a while loop, so a huge input cannot spin (the thesis's
/// angleAdjust loops and had mismatched bounds: 3.141593 vs -3.141539). Values already in range
/// come back unchanged, bit for bit. NaN stays NaN. An input so large that the subtraction has
/// no bits left for the remainder (|a| beyond ~1e8 rad in float, ~1e17 in double; only corrupt
/// data gets there) gives 0, still inside the range, never an out-of-range value.
PS_HD_INLINE float wrap_angle(float a) {
  if (a > kPiF || a <= -kPiF) {
    a = a - kTwoPiF * floorf((a + kPiF) / kTwoPiF);
    if (a <= -kPiF) a += kTwoPiF;
    if (a > kPiF) a -= kTwoPiF;
    a = (a > kPiF || a <= -kPiF) ? 0.0f : a;
  }
  return a;
}

PS_HD_INLINE double wrap_angle(double a) {
  if (a > kPi || a <= -kPi) {
    a = a - kTwoPi * floor((a + kPi) / kTwoPi);
    if (a <= -kPi) a += kTwoPi;
    if (a > kPi) a -= kTwoPi;
    a = (a > kPi || a <= -kPi) ? 0.0 : a;
  }
  return a;
}

}  // namespace poleslam::units
