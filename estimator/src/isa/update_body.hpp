// estimator/src/isa/update_body.hpp: the loop bodies of every motion_noise_* and update_range_*
// (one definition, included once by each instruction-set translation unit). Internal linkage on
// purpose: see POLESLAM_HD_LOCAL in units/hd.hpp.
#pragma once

#include "estimator/particle_steps.hpp"

namespace poleslam::estimator::isa {

// No calls and no branches per particle (Philox, fast_math.hpp): the compiler vectorises it.
static inline void motion_noise_body(uint64_t seed, uint64_t step, int32_t b, int32_t e, float* n0,
                                     float* n1) {
  for (int32_t i = b; i < e; ++i) {
    const NormalPair q =
        particle_motion_noise(RngKey{seed, step, static_cast<uint32_t>(i), RngStream::kMotion});
    n0[i - b] = q.n0;
    n1[i - b] = q.n1;
  }
}

static inline void update_range_body(Mode mode, Particle* particles, int32_t b, int32_t e,
                                     const ScanContext& sc, const UpdateParams& u,
                                     ParticleUpdateStats* stats) {
  // Each particle's update starts from the sine and cosine of its heading and waits for them;
  // computing them for a chunk of particles first, in one vectorised loop, takes that latency
  // out of every update.
  constexpr int32_t kChunk = 256;
  float theta[kChunk];
  float cs[kChunk];
  float sn[kChunk];
  for (int32_t cb = b; cb < e; cb += kChunk) {
    const int32_t n = e - cb < kChunk ? e - cb : kChunk;
    for (int32_t i = 0; i < n; ++i) theta[i] = particles[cb + i].pose.theta_rad;
    for (int32_t i = 0; i < n; ++i) ps_sincos(theta[i], &sn[i], &cs[i]);
    for (int32_t i = 0; i < n; ++i) {
      Particle* p = &particles[cb + i];
      stats[cb + i] = ParticleUpdateStats{};
      if (mode == Mode::kThesis) {
        thesis_update_oriented(p, cs[i], sn[i], sc, u, &stats[cb + i]);
      } else if (mode == Mode::kFastSlam2) {
        fastslam2_update_oriented(p, cs[i], sn[i], sc, u, static_cast<uint32_t>(cb + i),
                                  &stats[cb + i]);
      } else {
        fastslam1_update_oriented(p, cs[i], sn[i], sc, u, &stats[cb + i]);
      }
    }
  }
}

}  // namespace poleslam::estimator::isa
