// The motion-noise and update loops built with -mavx2 (estimator/CMakeLists.txt), chosen at init()
// when the CPU has AVX2. Measured on the benchmark host: about 7 % less time per fastslam1 step for
// the same bits. No FMA: -mavx2 does not enable it, and -ffp-contract=off would forbid contraction.
//
// Every function this file pulls in must have internal linkage (POLESLAM_HD_LOCAL): an inline
// function with external linkage compiled here could replace the baseline copy at link time and
// run AVX2 instructions on a CPU without them. The test estimator_isa_symbols checks the
// object file for such symbols.
#define POLESLAM_HD_LOCAL 1
#include "update_body.hpp"
#include "update_kernels.hpp"

#if !defined(__AVX2__)
#error "update_avx2.cpp must be compiled with -mavx2"
#endif

namespace poleslam::estimator::isa {

void motion_noise_avx2(uint64_t seed, uint64_t step, int32_t b, int32_t e, float* n0, float* n1) {
  motion_noise_body(seed, step, b, e, n0, n1);
}

void update_range_avx2(Mode mode, Particle* particles, int32_t b, int32_t e, const ScanContext& sc,
                       const UpdateParams& u, ParticleUpdateStats* stats) {
  update_range_body(mode, particles, b, e, sc, u, stats);
}

}  // namespace poleslam::estimator::isa
