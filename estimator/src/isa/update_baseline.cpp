// The update loop for the build's baseline instruction set (any x86-64, or the target CPU of a
// cross build).
#include "update_body.hpp"
#include "update_kernels.hpp"

namespace poleslam::estimator::isa {

void motion_noise_baseline(uint64_t seed, uint64_t step, int32_t b, int32_t e, float* n0,
                           float* n1) {
  motion_noise_body(seed, step, b, e, n0, n1);
}

void update_range_baseline(Mode mode, Particle* particles, int32_t b, int32_t e,
                           const ScanContext& sc, const UpdateParams& u,
                           ParticleUpdateStats* stats) {
  update_range_body(mode, particles, b, e, sc, u, stats);
}

}  // namespace poleslam::estimator::isa
