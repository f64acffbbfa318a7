// estimator/particle.hpp: one particle = a pose hypothesis and its own fixed-size map.
//
// Landmarks live in struct-of-arrays form inside the particle (lx[], ly[], ...), compacted so
// that slots [0, n) are in use. SoA lets the association loop over all landmarks vectorise; a
// fixed capacity means no allocation, ever. Trivially copyable: resampling is a memcpy and the
// CUDA backend moves particles as raw bytes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <type_traits>

#include "estimator/capacity.hpp"
#include "estimator/hd.hpp"
#include "estimator/types.hpp"

namespace poleslam::estimator {

struct Particle {
  Pose2 pose;
  float log_w;              ///< log weight, relative (max over particles kept near 0)
  int32_t n;                ///< landmarks in use: slots [0, n)
  float lx[kMaxLandmarks];  ///< landmark mean, world frame [m]
  float ly[kMaxLandmarks];
  float pxx[kMaxLandmarks];  ///< landmark covariance [m^2] (fastslam1; 0 in thesis mode)
  float pxy[kMaxLandmarks];
  float pyy[kMaxLandmarks];
  int32_t seen[kMaxLandmarks];        ///< number of sightings
  int32_t misses[kMaxLandmarks];      ///< consecutive scans expected in view but not seen
  uint32_t last_seen[kMaxLandmarks];  ///< scan index of the latest sighting
  int32_t id[kMaxLandmarks];          ///< known id (data sets with ids) or -1
  /// Which landmark this is across particles and time: set when a landmark is first made, from
  /// the scan and the observation (landmark_uid), so the copies of one hypothesis in many
  /// particles share it; carried through resampling and into the site map (site_map.hpp).
  uint32_t uid[kMaxLandmarks];
};

static_assert(std::is_trivially_copyable<Particle>::value, "particles are copied as bytes");

/// A particle without what thesis mode never uses: the landmark covariances and miss counts,
/// which stay 0 in a thesis-mode Particle. Otherwise the same members in the same order, so its
/// 32-bit words are exactly the words of a Particle that thesis mode reads and writes (125 of
/// 205). The CUDA backend stages these in shared memory, 500 bytes a particle instead of 820;
/// thesis mode's per-particle functions are templates over both types (same source, same bits).
struct ThesisParticle {
  Pose2 pose;
  float log_w;
  int32_t n;
  float lx[kMaxLandmarks];
  float ly[kMaxLandmarks];
  int32_t seen[kMaxLandmarks];
  uint32_t last_seen[kMaxLandmarks];
  int32_t id[kMaxLandmarks];
  uint32_t uid[kMaxLandmarks];
};
static_assert(std::is_trivially_copyable<ThesisParticle>::value, "particles are copied as bytes");

/// One per-landmark array of a particle kept where it lies in a word-major store (the CUDA
/// backend's: slot k at base[k * pitch]), not in the particle's own record. Not owning.
template <typename T>
struct StridedSlots {
  T* base;
  int64_t pitch;  ///< elements from one slot to the next
  PS_HD T& operator[](int32_t k) const { return base[static_cast<int64_t>(k) * pitch]; }
};

/// The fastslam modes' particle with its rarely touched per-landmark arrays left in place: the
/// pose, weight, means, covariances and sighting counts (the 125 words every candidate pair and
/// match reads, in Particle's order) in the record, misses, last_seen, id and uid through
/// StridedSlots. The CUDA backend stages this record in shared memory (568 bytes instead of 820,
/// so 6 blocks of 64 fit a multiprocessor instead of 4) and leaves the four arrays in its store.
/// The fastslam per-particle functions are templates over Particle and SplitParticle: the same
/// code and the same bits (tests/estimator/test_association.cpp).
struct SplitParticle {
  Pose2 pose;
  float log_w;
  int32_t n;
  float lx[kMaxLandmarks];
  float ly[kMaxLandmarks];
  float pxx[kMaxLandmarks];
  float pxy[kMaxLandmarks];
  float pyy[kMaxLandmarks];
  int32_t seen[kMaxLandmarks];
  StridedSlots<int32_t> misses;
  StridedSlots<uint32_t> last_seen;
  StridedSlots<int32_t> id;
  StridedSlots<uint32_t> uid;
};
static_assert(std::is_trivially_copyable<SplitParticle>::value, "staged as words");
static_assert(offsetof(SplitParticle, seen) == offsetof(Particle, seen) &&
                  offsetof(SplitParticle, misses) >= offsetof(Particle, misses),
              "a SplitParticle's record is Particle's first words, in order");

/// SplitParticle with the landmark covariances left in the store as well: a 65-word record (pose,
/// weight, n, means, sighting counts), 376 bytes with the seven StridedSlots. A variant of the
/// CUDA backend's staged record (POLESLAM_CUDA_STAGE=means: more blocks per multiprocessor, each
/// covariance read from the store), kept for measuring.
struct MeansParticle {
  Pose2 pose;
  float log_w;
  int32_t n;
  float lx[kMaxLandmarks];
  float ly[kMaxLandmarks];
  int32_t seen[kMaxLandmarks];
  StridedSlots<float> pxx;
  StridedSlots<float> pxy;
  StridedSlots<float> pyy;
  StridedSlots<int32_t> misses;
  StridedSlots<uint32_t> last_seen;
  StridedSlots<int32_t> id;
  StridedSlots<uint32_t> uid;
};
static_assert(std::is_trivially_copyable<MeansParticle>::value, "staged as words");

/// Whether particle type P carries landmark covariances and miss counts.
template <typename P>
struct CarriesCovariance : std::true_type {};
template <>
struct CarriesCovariance<ThesisParticle> : std::false_type {};

/// Landmark k's miss count (0 for a type that carries none: thesis mode never counts one).
template <typename P>
PS_HD_INLINE int32_t landmark_misses(const P& p, int32_t k) {
  if constexpr (CarriesCovariance<P>::value) {
    return p.misses[k];
  } else {
    (void)p;
    (void)k;
    return 0;
  }
}

/// Removes landmark slot k keeping the order of the others (order must not depend on anything
/// but the data, for determinism).
template <typename P>
PS_HD_INLINE void particle_remove_landmark(P* p, int32_t k) {
  for (int32_t i = k; i + 1 < p->n; ++i) {
    p->lx[i] = p->lx[i + 1];
    p->ly[i] = p->ly[i + 1];
    if constexpr (CarriesCovariance<P>::value) {
      p->pxx[i] = p->pxx[i + 1];
      p->pxy[i] = p->pxy[i + 1];
      p->pyy[i] = p->pyy[i + 1];
      p->misses[i] = p->misses[i + 1];
    }
    p->seen[i] = p->seen[i + 1];
    p->last_seen[i] = p->last_seen[i + 1];
    p->id[i] = p->id[i + 1];
    p->uid[i] = p->uid[i + 1];
  }
  p->n -= 1;
}

/// The uid of a landmark first made from observation j of scan `scan_index`. Unique until the
/// scan index has advanced by 2^26 (77 days at 10 scans per second); after that a uid can repeat
/// and the site map treats the newer landmark as the owner of the entry.
PS_HD_INLINE uint32_t landmark_uid(uint32_t scan_index, int32_t j) {
  return (scan_index << 6) | static_cast<uint32_t>(j & 63);
}

/// (A type without covariances (ThesisParticle) drops cxx, cxy and cyy: thesis mode passes 0.)
template <typename P>
PS_HD_INLINE void particle_set_landmark(P* p, int32_t k, float x, float y, float cxx, float cxy,
                                        float cyy, uint32_t scan_index, int32_t id, uint32_t uid) {
  p->lx[k] = x;
  p->ly[k] = y;
  if constexpr (CarriesCovariance<P>::value) {
    p->pxx[k] = cxx;
    p->pxy[k] = cxy;
    p->pyy[k] = cyy;
    p->misses[k] = 0;
  } else {
    (void)cxx;
    (void)cxy;
    (void)cyy;
  }
  p->seen[k] = 1;
  p->last_seen[k] = scan_index;
  p->id[k] = id;
  p->uid[k] = uid;
}

/// Writes the particle's confirmed landmarks (seen at least `confirm_seen` times; tentative
/// ones are hypotheses, not map) to `out` (room for kMaxLandmarks). @return how many.
PS_HD_INLINE int32_t particle_confirmed_map(const Particle& p, int32_t confirm_seen,
                                            MapLandmark* out) {
  int32_t n = 0;
  for (int32_t k = 0; k < p.n; ++k) {
    if (p.seen[k] < confirm_seen) continue;
    MapLandmark& l = out[n++];
    l.x_m = p.lx[k];
    l.y_m = p.ly[k];
    l.cov_xx = p.pxx[k];
    l.cov_xy = p.pxy[k];
    l.cov_yy = p.pyy[k];
    l.seen_count = p.seen[k];
    l.id = p.id[k];
    l.uid = p.uid[k];
  }
  return n;
}

PS_HD_INLINE void particle_reset(Particle* p, const Pose2& pose) {
  p->pose = pose;
  p->log_w = 0.0f;
  p->n = 0;
}

}  // namespace poleslam::estimator
