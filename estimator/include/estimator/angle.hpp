// estimator/angle.hpp: angle helpers shared by CPU and CUDA code.
#pragma once

#include <cmath>

#include "estimator/hd.hpp"

namespace poleslam::estimator {

constexpr float kPi = 3.14159265358979323846f;
constexpr float kTwoPi = 6.28318530717958647692f;

/// Wraps to (-pi, pi]. Uses floor, not a while loop, so a huge input cannot spin (the thesis's
/// angleAdjust loops and had mismatched bounds: 3.141593 vs -3.141539).
PS_HD_INLINE float wrap_angle(float a) {
  if (a > kPi || a <= -kPi) {
    a = a - kTwoPi * floorf((a + kPi) / kTwoPi);
    if (a <= -kPi) a += kTwoPi;
    if (a > kPi) a -= kTwoPi;
  }
  return a;
}

PS_HD_INLINE double wrap_angle(double a) {
  constexpr double kPiD = 3.14159265358979323846;
  if (a > kPiD || a <= -kPiD) {
    a = a - 2.0 * kPiD * floor((a + kPiD) / (2.0 * kPiD));
    if (a <= -kPiD) a += 2.0 * kPiD;
    if (a > kPiD) a -= 2.0 * kPiD;
  }
  return a;
}

}  // namespace poleslam::estimator
