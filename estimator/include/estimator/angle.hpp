// estimator/angle.hpp: the shared angle helpers (units/angle.hpp) under the estimator's names:
// its maths is single precision, so kPi and kTwoPi here are the float constants.
#pragma once

#include "units/angle.hpp"

namespace poleslam::estimator {

constexpr float kPi = units::kPiF;
constexpr float kTwoPi = units::kTwoPiF;
using units::wrap_angle;

}  // namespace poleslam::estimator
