// The update loop for the build's baseline instruction set (any x86-64, or the target CPU of a
// cross build).
#include "update_body.hpp"
#include "update_kernels.hpp"

namespace poleslam::estimator::isa {

void update_range_baseline(Mode mode, Particle* particles, int32_t b, int32_t e,
                           const ScanContext& sc, const UpdateParams& u,
                           ParticleUpdateStats* stats) {
  update_range_body(mode, particles, b, e, sc, u, stats);
}

}  // namespace poleslam::estimator::isa
