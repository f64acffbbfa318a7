// estimator/hd.hpp: PS_HD / PS_HD_INLINE for the per-particle maths. The macros live in
// units/hd.hpp, shared with units/angle.hpp (wrap_angle runs in the same kernels).
#pragma once

#include "units/hd.hpp"
