// estimator/src/isa/update_body.hpp: the loop body of every update_range_* (one definition,
// included once by each instruction-set translation unit). Internal linkage on purpose: see
// POLESLAM_HD_LOCAL in hd.hpp.
#pragma once

#include "estimator/particle_steps.hpp"

namespace poleslam::estimator::isa {

static inline void update_range_body(Mode mode, Particle* particles, int32_t b, int32_t e,
                                     const ScanContext& sc, const UpdateParams& u,
                                     ParticleUpdateStats* stats) {
  for (int32_t i = b; i < e; ++i) {
    stats[i] = ParticleUpdateStats{0, 0};
    if (mode == Mode::kThesis) {
      thesis_update_particle(&particles[i], sc, u, &stats[i]);
    } else {
      fastslam1_update_particle(&particles[i], sc, u, &stats[i]);
    }
  }
}

}  // namespace poleslam::estimator::isa
