// estimator/capacity.hpp: compile-time capacities. A build option can raise them
// (-DPOLESLAM_MAX_LANDMARKS=40); every array in the estimator is sized from here.
#pragma once

#include <cstdint>

#ifndef POLESLAM_MAX_LANDMARKS
#define POLESLAM_MAX_LANDMARKS 20
#endif
#ifndef POLESLAM_MAX_OBSERVATIONS
#define POLESLAM_MAX_OBSERVATIONS 32
#endif

namespace poleslam::estimator {

/// Landmark slots per particle (the thesis used 20).
constexpr int kMaxLandmarks = POLESLAM_MAX_LANDMARKS;
/// Observations one scan may carry; more are dropped and counted.
constexpr int kMaxObservations = POLESLAM_MAX_OBSERVATIONS;
/// Largest particle count init() accepts (memory, not maths, is the limit).
constexpr int32_t kMaxParticles = 1 << 22;

static_assert(kMaxLandmarks > 0 && kMaxLandmarks <= 64,
              "landmark slots: 1..64 (slot sets are 64-bit masks, indices uint8_t)");
static_assert(kMaxObservations > 0 && kMaxObservations <= 63,
              "observations per scan: 1..63 (pair indices are uint8_t)");

}  // namespace poleslam::estimator
