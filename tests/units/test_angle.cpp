// units/angle.hpp: the one wrap_angle and the one set of angle constants.
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <initializer_list>
#include <limits>

#include "units/angle.hpp"

using namespace poleslam::units;

namespace {
template <typename T>
bool same_bits(T a, T b) {
  return std::memcmp(&a, &b, sizeof(T)) == 0;
}
}  // namespace

TEST_CASE("constants equal the literal values, in double and in float") {
  CHECK(kPi == 3.14159265358979323846);
  CHECK(kTwoPi == 6.28318530717958647692);
  CHECK(kHalfPi == 1.57079632679489661923);
  // The float constants must be the same floats the estimator always compared against (its
  // golden trace depends on them): the rounding of the decimal literal, not of a float product.
  CHECK(kPiF == 3.14159265358979323846f);
  CHECK(kTwoPiF == 6.28318530717958647692f);
  CHECK(kHalfPiF == 1.57079632679489661923f);
  CHECK(kQuarterPiF == 0.785398163397448309616f);
  CHECK(kHalfPiF == 1.57079637f);  // the hi parts of fast_math.hpp's two-part pi constants
  CHECK(kPiF == 3.14159274f);
  CHECK(kDegToRadF == 3.14159265358979323846f / 180.0f);
  CHECK(180.0 * kDegToRad == doctest::Approx(kPi).epsilon(1e-15));
  CHECK(kRadToDeg * kDegToRad == doctest::Approx(1.0).epsilon(1e-15));
}

TEST_CASE("wrap_angle maps into (-pi, pi], double") {
  CHECK(wrap_angle(0.0) == 0.0);
  CHECK(wrap_angle(kPi) == kPi);   // the upper bound is inside
  CHECK(wrap_angle(-kPi) == kPi);  // the lower bound is not
  CHECK(wrap_angle(3 * kPi / 2) == doctest::Approx(-kPi / 2));
  CHECK(wrap_angle(-7 * kPi / 2) == doctest::Approx(kPi / 2));
  CHECK(wrap_angle(1e9) <= kPi);
  CHECK(wrap_angle(1e9) > -kPi);
  CHECK(std::fabs(wrap_angle(1e9) - std::remainder(1e9, kTwoPi)) < 1e-6);
}

TEST_CASE("wrap_angle maps into (-pi, pi], float, without loops") {
  CHECK(wrap_angle(3.0f * kPiF) == doctest::Approx(kPiF));
  CHECK(wrap_angle(-kPiF) == kPiF);
  CHECK(wrap_angle(1e7f) <= kPiF);
  CHECK(wrap_angle(1e7f) > -kPiF);
  CHECK(wrap_angle(-1e30f) > -kPiF);  // a loop would never end here; no bits left: 0
  CHECK(wrap_angle(-1e30f) <= kPiF);
  CHECK(wrap_angle(1e300) <= kPi);
  CHECK(wrap_angle(1e300) > -kPi);
}

TEST_CASE("wrap_angle leaves angles in range unchanged, bit for bit, and NaN as NaN") {
  for (double a : {-3.14159, -1.0, -0.0, 0.0, 1e-300, 0.5, 3.0, kPi}) {
    CHECK(same_bits(wrap_angle(a), a));
    const float f = static_cast<float>(a);
    if (f > -kPiF && f <= kPiF) CHECK(same_bits(wrap_angle(f), f));
  }
  CHECK(std::isnan(wrap_angle(std::numeric_limits<double>::quiet_NaN())));
  CHECK(std::isnan(wrap_angle(std::numeric_limits<float>::quiet_NaN())));
}
