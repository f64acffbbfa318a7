// estimator/src/isa/update_kernels.hpp: the CPU backend's motion-noise and measurement-update
// loops, compiled once per instruction set (update_baseline.cpp, update_avx2.cpp) from the same
// per-particle functions. IEEE operations round the same in every vector width and nothing is
// reassociated (-fno-fast-math, -ffp-contract=off), so each build gives the same bits; the
// wider one only runs the vectorised loops in fewer, wider instructions.
#pragma once

#include <cstdint>

#include "estimator/config.hpp"
#include "estimator/particle.hpp"
#include "estimator/scan_context.hpp"

namespace poleslam::estimator::isa {

// ParticleFilterCpu holds the chosen pair as plain function pointers of these signatures.

/// Motion noise of particles [b, e) for step `step`: n0[i - b], n1[i - b] are
/// particle_motion_noise(RngKey{seed, step, i, kMotion}).
void motion_noise_baseline(uint64_t seed, uint64_t step, int32_t b, int32_t e, float* n0,
                           float* n1);

/// Measurement update of particles [b, e): association, EKF, weight and bookkeeping.
void update_range_baseline(Mode mode, Particle* particles, int32_t b, int32_t e,
                           const ScanContext& sc, const UpdateParams& u,
                           ParticleUpdateStats* stats);

#if defined(POLESLAM_HAVE_AVX2_KERNELS)
void motion_noise_avx2(uint64_t seed, uint64_t step, int32_t b, int32_t e, float* n0, float* n1);
void update_range_avx2(Mode mode, Particle* particles, int32_t b, int32_t e, const ScanContext& sc,
                       const UpdateParams& u, ParticleUpdateStats* stats);
#endif

}  // namespace poleslam::estimator::isa
