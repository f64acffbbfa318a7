// estimator/rng.hpp: counter-based random numbers keyed by (seed, step, particle, draw).
//
// Every draw is a pure function of its key, so results do not depend on thread count, thread
// scheduling or backend (CPU/CUDA): particle 17 of step 42 gets the same noise everywhere.
// Philox4x32-10 from Random123 (header-only, host and device).
#pragma once

#include <cmath>
#include <cstdint>

#include <Random123/philox.h>

#include "estimator/fast_math.hpp"
#include "estimator/hd.hpp"

namespace poleslam::estimator {

/// Draw streams: which part of the algorithm consumes a draw, so that adding a draw to one part
/// never shifts the numbers another part sees.
enum class RngStream : uint32_t {
  kInit = 1,
  kMotion = 2,
  kResample = 3,
  kProposal = 4,  ///< FastSLAM 2.0's pose draw at an update
};

struct RngKey {
  uint64_t seed;
  uint64_t step;
  uint32_t particle;
  RngStream stream;
};

/// Four independent 32-bit words for (key, block). One block yields 4 uniforms or 2 normals.
PS_HD_INLINE r123::Philox4x32::ctr_type rng_block(const RngKey& k, uint32_t block) {
  r123::Philox4x32 gen;
  r123::Philox4x32::ctr_type ctr = {{static_cast<uint32_t>(k.step),
                                     static_cast<uint32_t>(k.step >> 32), k.particle,
                                     (static_cast<uint32_t>(k.stream) << 24) ^ block}};
  r123::Philox4x32::key_type key = {
      {static_cast<uint32_t>(k.seed), static_cast<uint32_t>(k.seed >> 32)}};
  return gen(ctr, key);
}

/// Uniform in (0, 1): 23 random bits, offset by half a step so 0 and 1 never occur (log-safe;
/// with 24 bits the top value would round to exactly 1.0f).
PS_HD_INLINE float u32_to_open01(uint32_t u) {
  return (static_cast<float>(u >> 9) + 0.5f) * (1.0f / 8388608.0f);
}

/// Uniform in [0, 1) with 53 bits, for resampling positions over large particle counts.
PS_HD_INLINE double u64_to_unit(uint32_t hi, uint32_t lo) {
  const uint64_t bits = ((static_cast<uint64_t>(hi) << 32) | lo) >> 11;
  return static_cast<double>(bits) * (1.0 / 9007199254740992.0);
}

/// Two standard normals (one Box-Muller pair on words 0 and 1 of the block). The logarithm,
/// sine and cosine are fast_math.hpp's, so the draws vectorise over particles and are the same
/// bits on the CPU and the GPU.
struct NormalPair {
  float n0, n1;
};

PS_HD_INLINE NormalPair rng_normals2(const RngKey& k, uint32_t block) {
  const r123::Philox4x32::ctr_type r = rng_block(k, block);
  const float rad = sqrtf(-2.0f * ps_log(u32_to_open01(r.v[0])));
  float s;
  float c;
  ps_sincos_turns(u32_to_open01(r.v[1]), &s, &c);
  return NormalPair{rad * c, rad * s};
}

/// Four standard normals from one block (two Box-Muller pairs).
struct NormalQuad {
  float n[4];
};

PS_HD_INLINE NormalQuad rng_normals4(const RngKey& k, uint32_t block) {
  const r123::Philox4x32::ctr_type r = rng_block(k, block);
  NormalQuad q;
  for (int i = 0; i < 2; ++i) {
    const float u1 = u32_to_open01(r.v[2 * i]);
    const float u2 = u32_to_open01(r.v[2 * i + 1]);
    const float rad = sqrtf(-2.0f * ps_log(u1));
    float s;
    float c;
    ps_sincos_turns(u2, &s, &c);
    q.n[2 * i] = rad * c;
    q.n[2 * i + 1] = rad * s;
  }
  return q;
}

}  // namespace poleslam::estimator
