// estimator/particle_steps.hpp: everything one particle does in one step, as plain
// __host__ __device__ functions. The CPU backend calls them in a loop over particles, the CUDA
// backend calls them from thin kernels; no maths lives anywhere else.
#pragma once

#include <cmath>
#include <cstdint>

#include "estimator/angle.hpp"
#include "estimator/config.hpp"
#include "estimator/fast_math.hpp"
#include "estimator/hd.hpp"
#include "estimator/landmark_ekf.hpp"
#include "estimator/landmark_mask.hpp"
#include "estimator/motion_model.hpp"
#include "estimator/particle.hpp"
#include "estimator/rng.hpp"
#include "estimator/scan_context.hpp"
#include "estimator/sensor_pose.hpp"

namespace poleslam::estimator {

// ---------------------------------------------------------------------------------------------
// Motion
// ---------------------------------------------------------------------------------------------

/// The random part of one particle's motion step: two standard normals keyed by `key`. Split
/// from the deterministic part so the CPU backend can draw for many particles in one vectorised
/// loop (estimator/src/isa/); particle_predict_* is the two in sequence.
PS_HD_INLINE NormalPair particle_motion_noise(const RngKey& key) {
  return rng_normals2(key, 0);
}

/// The particle's new pose from wheel increments and its noise draw `q`. Thesis mode integrates
/// with the thesis's midpoint formula, fastslam1 with the exact arc; the noise model is the same.
PS_HD_INLINE void particle_apply_wheels(Particle* p, float left_rad, float right_rad,
                                        const RobotGeometry& g, const MotionNoise& noise, Mode mode,
                                        const NormalPair& q) {
  float l;
  float r;
  perturb_wheels(left_rad, right_rad, noise, q.n0, q.n1, &l, &r);
  float ds;
  float dth;
  wheels_to_motion(l, r, g, &ds, &dth);
  p->pose =
      (mode == Mode::kThesis) ? motion_thesis(p->pose, ds, dth) : motion_arc(p->pose, ds, dth);
}

/// Samples the particle's new pose from wheel increments.
PS_HD_INLINE void particle_predict_wheels(Particle* p, float left_rad, float right_rad,
                                          const RobotGeometry& g, const MotionNoise& noise,
                                          Mode mode, const RngKey& key) {
  particle_apply_wheels(p, left_rad, right_rad, g, noise, mode, particle_motion_noise(key));
}

/// The particle's new pose from a body twist held for dt and its noise draw `q`.
PS_HD_INLINE void particle_apply_twist(Particle* p, float v_mps, float w_radps, float dt_s,
                                       const MotionNoise& noise, Mode mode, const NormalPair& q) {
  float v;
  float w;
  perturb_twist(v_mps, w_radps, noise, q.n0, q.n1, &v, &w);
  p->pose = (mode == Mode::kThesis) ? motion_thesis(p->pose, v * dt_s, w * dt_s)
                                    : motion_arc(p->pose, v * dt_s, w * dt_s);
}

/// Samples the particle's new pose from a body twist held for dt.
PS_HD_INLINE void particle_predict_twist(Particle* p, float v_mps, float w_radps, float dt_s,
                                         const MotionNoise& noise, Mode mode, const RngKey& key) {
  particle_apply_twist(p, v_mps, w_radps, dt_s, noise, mode, particle_motion_noise(key));
}

/// out = L z for the lower Cholesky factor L of the packed symmetric positive-semidefinite c
/// (directions without spread get none; no square root of a negative number).
PS_HD_INLINE void sym3_chol_apply(const float* c, const float* z, float* out) {
  const float l00 = c[0] > 0.0f ? sqrtf(c[0]) : 0.0f;
  const float l10 = l00 > 0.0f ? c[1] / l00 : 0.0f;
  const float l20 = l00 > 0.0f ? c[2] / l00 : 0.0f;
  const float d1 = c[3] - l10 * l10;
  const float l11 = d1 > 0.0f ? sqrtf(d1) : 0.0f;
  const float l21 = l11 > 0.0f ? (c[4] - l20 * l10) / l11 : 0.0f;
  const float d2 = c[5] - l20 * l20 - l21 * l21;
  const float l22 = d2 > 0.0f ? sqrtf(d2) : 0.0f;
  out[0] = l00 * z[0];
  out[1] = l10 * z[0] + l11 * z[1];
  out[2] = l20 * z[0] + l21 * z[1] + l22 * z[2];
}

/// FastSLAM 2.0 after a long stretch without an update: the particle's pose takes a draw z from
/// the motion prior q_robot (MotionCovariance, robot frame) now.
PS_HD_INLINE void particle_diffuse(Particle* p, const float* q_robot, const NormalQuad& z) {
  float e[3];
  sym3_chol_apply(q_robot, z.n, e);
  float s;
  float c;
  ps_sincos(p->pose.theta_rad, &s, &c);
  p->pose.x_m += c * e[0] - s * e[1];
  p->pose.y_m += s * e[0] + c * e[1];
  p->pose.theta_rad = wrap_angle(p->pose.theta_rad + e[2]);
}

/// Initial particle: `pose` spread by the configured sigmas.
PS_HD_INLINE void particle_init(Particle* p, const Pose2& pose, float sigma_xy, float sigma_th,
                                const RngKey& key) {
  const NormalQuad q = rng_normals4(key, 0);
  Pose2 s;
  s.x_m = pose.x_m + sigma_xy * q.n[0];
  s.y_m = pose.y_m + sigma_xy * q.n[1];
  s.theta_rad = wrap_angle(pose.theta_rad + sigma_th * q.n[2]);
  particle_reset(p, s);
}

// ---------------------------------------------------------------------------------------------
// Map-full policy
// ---------------------------------------------------------------------------------------------

/// Slot for a new landmark, or -1 when the policy drops it. Slots touched this scan (their
/// `last_seen` is `scan_index`: matched and new landmarks alike) are never evicted. The victim is
/// the tentative landmark with the fewest sightings, then the most misses, then the lowest slot;
/// under kReplaceStale, when no tentative landmark is free, the confirmed landmark outside
/// `visible` (the slots the scanner can see now) with the oldest sighting, then the lowest slot.
/// A deterministic choice.
template <typename P>
PS_HD_INLINE int32_t particle_new_slot(P* p, uint32_t scan_index, LandmarkMask visible,
                                       const UpdateParams& u, ParticleUpdateStats* st) {
  if (p->n < kMaxLandmarks) return p->n++;
  if (u.map_full != MapFullPolicy::kDropObservation) {
    // One integer per slot orders the candidates and the victim is its minimum: one vectorised,
    // branch-free loop (a compare-and-branch per slot mispredicted; a running argmin was a
    // serial chain). Tentative keys (top bit clear) come before stale confirmed ones (top bit
    // set). Tentative: seen < confirm_seen <= 128 (8 bits), misses < tentative_max_misses <=
    // 65535 (16 bits), slot (8 bits); confirmed: the scan index of the last sighting (32 bits),
    // slot (8 bits). FilterConfig validation keeps the fields in range.
    // (Two loops: the compiler vectorises each, not the two fused.)
    uint64_t key[kMaxLandmarks];
    const int32_t n = p->n;
    const bool stale_ok = u.map_full == MapFullPolicy::kReplaceStale;
    for (int32_t k = 0; k < n; ++k) {
      const bool tentative = p->seen[k] < u.confirm_seen;
      const uint64_t tent_key =
          (static_cast<uint64_t>(p->seen[k]) << 24) |
          (static_cast<uint64_t>((0xffffu - static_cast<uint32_t>(landmark_misses(*p, k))) &
                                 0xffffu)
           << 8) |
          static_cast<uint64_t>(k);
      const uint64_t stale_key =
          (1ull << 63) | (static_cast<uint64_t>(p->last_seen[k]) << 8) | static_cast<uint64_t>(k);
      const bool out_of_view = ((visible >> k) & 1u) == 0;
      const bool fresh = p->last_seen[k] == scan_index;
      const bool eligible = (!fresh) & (tentative | (stale_ok & out_of_view));
      key[k] = eligible ? (tentative ? tent_key : stale_key) : ~0ull;
    }
    uint64_t best = ~0ull;
    for (int32_t k = 0; k < n; ++k) best = key[k] < best ? key[k] : best;
    const int32_t victim = best == ~0ull ? -1 : static_cast<int32_t>(best & 0xffu);
    if (victim >= 0) {
      st->map_full_evictions++;
      return victim;
    }
  }
  st->map_full_drops++;
  return -1;
}

// ---------------------------------------------------------------------------------------------
// FastSLAM 1.0 measurement update (one particle)
// ---------------------------------------------------------------------------------------------

/// The (observation, landmark) candidates of one particle and their predictions, struct of
/// arrays. Entries [0, gated) are inside the association gate; [gated, count) wait for
/// pair_table_evaluate. Evaluating waiting entries together in one branch-free loop lets the
/// host compiler run several per vector instruction (-O3; the same bits as one by one); the GPU
/// runs the same loop per thread. The evaluation also computes each pair's EKF step, so the
/// update of a matched landmark is only a write-back: nearly every gated pair is matched (in
/// the benchmark 6.0 gated pairs per particle and scan, 5.9 matched), and the EKF maths
/// vectorises here but not one match at a time.
constexpr int32_t kPairsPerObservation = 4;
constexpr int32_t kMaxGatedPairs = kPairsPerObservation * kMaxObservations;
constexpr int32_t kPairWait = 16;  ///< waiting room: evaluation runs at least this many at once
constexpr int32_t kPairSlots = kMaxGatedPairs + kPairWait;
static_assert(kPairSlots <= 255, "pair indices are uint8_t");
/// Evaluation runs over whole groups of four: up to three rows past the last entry are padded.
constexpr int32_t kPairRows = kPairSlots + 3;
struct PairTable {
  int32_t count;
  int32_t gated;
  int32_t run_j;      ///< observation of the latest gated entries (-1: none yet)
  int32_t run_first;  ///< its first gated entry
  uint8_t j[kPairRows];
  uint8_t k[kPairRows];
  // Inputs: landmark in the robot frame, its world offset from the robot, its covariance, the
  // observed range and the unit vector of the observation (robot frame).
  float rx[kPairRows], ry[kPairRows], wx[kPairRows], wy[kPairRows];
  float pa[kPairRows], pb[kPairRows], pc[kPairRows];
  float zr[kPairRows], ux[kPairRows], uy[kPairRows];
  float e2[kPairRows];  ///< squared distance of landmark and observation (scanner frame)
  /// The landmark is confirmed (seen >= confirm_seen): only then may same_pole_m associate it
  /// beyond the gate (read while gating, so it is not moved with the gated entries).
  uint8_t conf[kPairRows];
  // Outputs. state: 0 unusable (landmark on the robot, singular S), 1 ready, 2 bearing needs
  // atan2 (the fix-up pass sets it, then 1). d2: Mahalanobis distance; det: det S; (dmx, dmy):
  // the EKF's mean correction; (qa, qb, qc): the posterior covariance.
  int32_t state[kPairRows];
  float d2[kPairRows], det[kPairRows];
  float dmx[kPairRows], dmy[kPairRows], qa[kPairRows], qb[kPairRows], qc[kPairRows];
  // For the pose terms of the matches (PairEval).
  float nr[kPairRows], nb[kPairRows], sa[kPairRows], sb[kPairRows], sc[kPairRows];
  float h00[kPairRows], h01[kPairRows], h10[kPairRows], h11[kPairRows];
};

/// One (observation, landmark) pair evaluated: see pair_evaluate.
struct PairEval {
  int32_t state;   ///< 0 unusable, 1 ready, 2 bearing needs atan2 (only when !kExact)
  float d2;        ///< Mahalanobis distance of the innovation
  float det;       ///< det S
  float dmx, dmy;  ///< the EKF's mean correction (world frame)
  Sym2 post;       ///< the landmark's posterior covariance
  /// What the pose terms of the match need (PoseInfo): the innovation, S, and the Jacobian of
  /// (range, bearing) with respect to the landmark (world frame).
  float nr, nb;
  Sym2 s;
  Mat2 h;
};

/// FastSLAM 2.0's motion prior as the pair evaluation needs it: its covariance Q in the world
/// frame (packed xx xy xt yy yt tt) and d(scanner position)/d(heading).
struct PoseTerm {
  float q[6];
  float dsx, dsy;
};

/// J Q J^T for the pose Jacobian J of a pair with landmark Jacobian h (pose_info_add's J).
PS_HD_INLINE Sym2 pose_term_cov(const Mat2& h, const PoseTerm& pt) {
  const float jr[3] = {-h.m00, -h.m01, -(h.m00 * pt.dsx + h.m01 * pt.dsy)};
  const float jb[3] = {-h.m10, -h.m11, -(h.m10 * pt.dsx + h.m11 * pt.dsy) - 1.0f};
  const float* q = pt.q;
  // Q jr and Q jb
  const float qr0 = q[0] * jr[0] + q[1] * jr[1] + q[2] * jr[2];
  const float qr1 = q[1] * jr[0] + q[3] * jr[1] + q[4] * jr[2];
  const float qr2 = q[2] * jr[0] + q[4] * jr[1] + q[5] * jr[2];
  const float qb0 = q[0] * jb[0] + q[1] * jb[1] + q[2] * jb[2];
  const float qb1 = q[1] * jb[0] + q[3] * jb[1] + q[4] * jb[2];
  const float qb2 = q[2] * jb[0] + q[4] * jb[1] + q[5] * jb[2];
  return Sym2{jr[0] * qr0 + jr[1] * qr1 + jr[2] * qr2, jr[0] * qb0 + jr[1] * qb1 + jr[2] * qb2,
              jb[0] * qb0 + jb[1] * qb1 + jb[2] * qb2};
}

/// The range variance of an observation at range r: (sigma_range_m + sigma_range_rel r)^2
/// (SensorModel). With sigma_range_rel 0 it is sigma_range_m^2, bit for bit.
PS_HD_INLINE float observation_range_var(float sr_m, float sr_rel, float range_m) {
  const float sr = sr_m + sr_rel * range_m;
  return sr * sr;
}

/// Predicted range and bearing, Jacobian (world frame), innovation covariance S = H P H^T + R,
/// its inverse and determinant, innovation, Mahalanobis distance and EKF step of one pair: the
/// landmark at (lrx, lry) in the scanner frame and (wx, wy) from the scanner in the world frame
/// with covariance pk, the observation at range zr along the unit vector (ux, uy) of the scanner
/// frame, whose range sd is sr_m + sr_rel zr. kExact: the bearing from atan2; otherwise from a
/// series where that is exact (state 1) or not at all (state 2: evaluate again with kExact). kPose
/// (FastSLAM 2.0): the distance and determinant are those of S + J Q J^T, the observation's spread
/// with the motion prior's pose uncertainty (`pose`); s stays S, and no EKF step is computed (it is
/// made at the drawn pose).
template <bool kExact, bool kPose = false>
PS_HD_INLINE PairEval pair_evaluate(float lrx, float lry, float wx, float wy, const Sym2& pk,
                                    float zr, float ux, float uy, float sr_m, float sr_rel,
                                    float sb2, const PoseTerm* pose = nullptr) {
  const float q = lrx * lrx + lry * lry;
  const float r = sqrtf(q);
  const float inv_r = 1.0f / r;
  const float inv_q = inv_r * inv_r;
  const Mat2 h{wx * inv_r, wy * inv_r, -wy * inv_q, wx * inv_q};
  Sym2 sm = congruence(h, pk);
  sm.a += observation_range_var(sr_m, sr_rel, zr);
  sm.c += sb2;
  const float d = det(sm);
  const float inv = 1.0f / d;  // as inverse(); used only where d > 0
  const Sym2 si{sm.c * inv, -sm.b * inv, sm.a * inv};
  // Bearing innovation = signed angle from the predicted to the observed direction; for the
  // small angles that matter a series replaces atan2 (error < 1e-9 rad below 0.1 rad).
  const float cross = lrx * uy - lry * ux;
  const float dot = lrx * ux + lry * uy;
  float nb;
  int32_t small;
  if (kExact) {
    nb = ps_atan2(cross, dot);
    small = 1;
  } else {
    const float tn = cross / dot;
    const float t2 = tn * tn;
    const float series = tn * (1.0f - t2 * (1.0f / 3.0f - t2 * (0.2f - t2 * (1.0f / 7.0f))));
    small = (dot > 0.0f) & (fabsf(cross) < 0.1f * dot);
    // series * 1 is exact; where the series does not apply (possibly inf or NaN here) the
    // entry is evaluated again with kExact.
    nb = series * static_cast<float>(small);
  }
  const float nr = zr - r;
  PairEval e;
  e.nr = nr;
  e.nb = nb;
  e.s = sm;
  e.h = h;
  if (kPose) {
    const Sym2 jq = pose_term_cov(h, *pose);
    const Sym2 sf{sm.a + jq.a, sm.b + jq.b, sm.c + jq.c};
    const float df = det(sf);
    const float invf = 1.0f / df;
    const Sym2 sfi{sf.c * invf, -sf.b * invf, sf.a * invf};
    e.state = ((q > 1e-12f) & (d > 0.0f) & (df > 0.0f)) * (2 - small);
    e.d2 = quad(sfi, nr, nb);
    e.det = df;
    e.dmx = 0.0f;
    e.dmy = 0.0f;
    e.post = pk;
    return e;
  }
  const int32_t usable = (q > 1e-12f) & (d > 0.0f);
  e.state = usable * (2 - small);
  e.d2 = quad(si, nr, nb);
  e.det = d;
  e.post = ekf_posterior(pk, h, sm, si, nr, nb, &e.dmx, &e.dmy);
  return e;
}

/// Table row `row` takes the evaluation e (PairTable or LeanPairTable); the pose terms (nr ..
/// h11) only when `pose_terms`.
template <typename T>
PS_HD_INLINE void pair_table_store(T* t, int32_t row, const PairEval& e, bool pose_terms) {
  t->d2[row] = e.d2;
  t->det[row] = e.det;
  t->dmx[row] = e.dmx;
  t->dmy[row] = e.dmy;
  t->qa[row] = e.post.a;
  t->qb[row] = e.post.b;
  t->qc[row] = e.post.c;
  if (pose_terms) {
    t->nr[row] = e.nr;
    t->nb[row] = e.nb;
    t->sa[row] = e.s.a;
    t->sb[row] = e.s.b;
    t->sc[row] = e.s.c;
    t->h00[row] = e.h.m00;
    t->h01[row] = e.h.m01;
    t->h10[row] = e.h.m10;
    t->h11[row] = e.h.m11;
  }
}

/// pair_evaluate of table entry i.
template <bool kExact, bool kPose>
PS_HD_INLINE void pair_table_predict(PairTable* t, int32_t i, float sr_m, float sr_rel, float sb2,
                                     const PoseTerm* pose) {
  const PairEval e = pair_evaluate<kExact, kPose>(t->rx[i], t->ry[i], t->wx[i], t->wy[i],
                                                  Sym2{t->pa[i], t->pb[i], t->pc[i]}, t->zr[i],
                                                  t->ux[i], t->uy[i], sr_m, sr_rel, sb2, pose);
  t->state[i] = e.state;
  pair_table_store(t, i, e, true);
}

/// Evaluates the waiting entries [gated, count).
template <bool kPose>
PS_HD_INLINE void pair_table_evaluate(PairTable* t, float sr_m, float sr_rel, float sb2,
                                      const PoseTerm* pose) {
  // Whole groups of four, so the host compiler's vector loop leaves no scalar remainder. The
  // padding rows get a harmless landmark 1 m ahead (no inf, NaN or subnormal to slow the lanes).
  const int32_t end = t->gated + ((t->count - t->gated + 3) & ~3);
  for (int32_t i = t->count; i < end; ++i) {
    t->rx[i] = 1.0f;
    t->ry[i] = 0.0f;
    t->wx[i] = 1.0f;
    t->wy[i] = 0.0f;
    t->pa[i] = 1.0f;
    t->pb[i] = 0.0f;
    t->pc[i] = 1.0f;
    t->zr[i] = 1.0f;
    t->ux[i] = 1.0f;
    t->uy[i] = 0.0f;
  }
  for (int32_t i = t->gated; i < end; ++i)
    pair_table_predict<false, kPose>(t, i, sr_m, sr_rel, sb2, pose);
  // The rare entries outside the series' range: exact bearing, then their distance.
  for (int32_t i = t->gated; i < t->count; ++i) {
    if (t->state[i] == 2) pair_table_predict<true, kPose>(t, i, sr_m, sr_rel, sb2, pose);
  }
}

/// Copies what the association and update read of entry `from` to entry `to` (PairTable or
/// LeanPairTable: the same output fields).
template <typename T>
PS_HD_INLINE void pair_table_move(T* t, int32_t from, int32_t to) {
  t->j[to] = t->j[from];
  t->k[to] = t->k[from];
  t->d2[to] = t->d2[from];
  t->det[to] = t->det[from];
  t->dmx[to] = t->dmx[from];
  t->dmy[to] = t->dmy[from];
  t->qa[to] = t->qa[from];
  t->qb[to] = t->qb[from];
  t->qc[to] = t->qc[from];
  t->nr[to] = t->nr[from];
  t->nb[to] = t->nb[from];
  t->sa[to] = t->sa[from];
  t->sb[to] = t->sb[from];
  t->sc[to] = t->sc[from];
  t->h00[to] = t->h00[from];
  t->h01[to] = t->h01[from];
  t->h10[to] = t->h10[from];
  t->h11[to] = t->h11[from];
}

/// What gating decides for one evaluated entry (pair_gate_one).
struct GateInfo {
  int32_t j;  ///< the entry's observation
  int32_t usable;
  float d2;      ///< Mahalanobis distance
  float e2;      ///< squared distance (scanner frame)
  int32_t conf;  ///< the landmark is confirmed
};

/// Gating of one evaluated entry, the next in discovery order (see pair_table_take): updates the
/// observation's least distances and its best pair, and returns the row [0, *g] the entry's
/// outputs belong in (*g: a new gated entry, and *g grows; below: it replaces the farthest of its
/// observation's kept entries), or -1 when it is not kept. The caller puts them there. T: the
/// rows [0, *g) hold the gated entries' outputs (PairTable or LeanPairTable).
template <typename T>
PS_HD_INLINE int32_t pair_gate_one(T* t, int32_t* g, const GateInfo& e, const ScanContext& sc,
                                   const UpdateParams& u, float* best_d2, float* best_e2,
                                   int32_t* best_pair) {
  // Selects, not branches, in the common path: which candidates pass is data.
  const int32_t j = e.j;
  const bool usable = e.usable != 0;
  const float d2 = e.d2;
  const float e2 = e.e2;
  best_d2[j] = (usable & (d2 < best_d2[j])) ? d2 : best_d2[j];
  best_e2[j] = e2 < best_e2[j] ? e2 : best_e2[j];
  // Inside the gate, or closer than poles can stand to each other to a confirmed landmark (the
  // same pole, whatever the configured noise: a noise set too low must not map a pole twice).
  // Not to a tentative one: clutter on a wall near the scanner falls within same_pole_m of an
  // earlier false return often enough to confirm it (the busy warehouse: 16-18 spurious poles
  // on the walls), while inside the gate it almost never does.
  const bool floor = (e2 < u.same_pole2) & (e.conf != 0);
  const bool accept = usable & ((sc.known_id[j] >= 0) | (d2 < u.gate_d2) | floor);
  if (j != t->run_j) {  // the gated entries of one observation are contiguous
    t->run_j = j;
    t->run_first = *g;
  }
  if (accept && *g - t->run_first >= kPairsPerObservation) {
    // Full: replace the farthest kept entry (the last of equals) if this one is nearer.
    int32_t worst = t->run_first;
    for (int32_t r = t->run_first + 1; r < *g; ++r) {
      if (t->d2[r] >= t->d2[worst]) worst = r;
    }
    if (!(d2 < t->d2[worst])) return -1;
    const bool was_best = best_pair[j] == worst;
    const bool better = was_best || d2 < t->d2[best_pair[j]];
    if (better) best_pair[j] = worst;
    return worst;
  }
  const int32_t bp = best_pair[j];
  const bool better = accept & ((bp < 0) | (d2 < t->d2[bp < 0 ? 0 : bp]));
  best_pair[j] = better ? *g : bp;
  if (!accept) return -1;
  return (*g)++;
}

/// Gating of the evaluated waiting entries, in their order: the least Mahalanobis and Euclidean
/// distances per observation (for the new-landmark decision) and the entries inside the gate or
/// within same_pole_m (any distance for a known id), moved down to [0, gated). Then nothing
/// waits.
///
/// An observation keeps at most kPairsPerObservation gated landmarks, its nearest (a farther
/// one replaces its farthest). With the table's room of kPairsPerObservation per observation a
/// crowd of landmarks near the first observations can therefore never starve the later ones;
/// the greedy pass loses nothing it would use unless that many closer observations took the
/// nearer landmarks first.
PS_HD_INLINE void pair_table_take(PairTable* t, const ScanContext& sc, const UpdateParams& u,
                                  float* best_d2, float* best_e2, int32_t* best_pair) {
  int32_t g = t->gated;
  for (int32_t i = t->gated; i < t->count; ++i) {
    const GateInfo e{t->j[i], t->state[i] != 0 ? 1 : 0, t->d2[i], t->e2[i], t->conf[i]};
    const int32_t row = pair_gate_one(t, &g, e, sc, u, best_d2, best_e2, best_pair);
    // (row <= i: outputs only are read from here on)
    if (row >= 0 && row != i) pair_table_move(t, i, row);
  }
  t->gated = g;
  t->count = g;
}

/// One candidate pair as found: observation j, landmark k, and pair_evaluate's inputs (see
/// PairTable), e2 and conf.
struct PairCandidate {
  int32_t j, k;
  float rx, ry, wx, wy, pa, pb, pc, zr, ux, uy, e2;
  int32_t conf;
};

/// PairTable: stores the candidate; a full table is evaluated and gated.
template <bool kPose>
PS_HD_INLINE void pair_table_add(PairTable* t, const PairCandidate& c, const ScanContext& sc,
                                 const UpdateParams& u, float sr_m, float sr_rel, float sb2,
                                 const PoseTerm* pose, float* best_d2, float* best_e2,
                                 int32_t* best_pair) {
  const int32_t i = t->count++;
  t->j[i] = static_cast<uint8_t>(c.j);
  t->k[i] = static_cast<uint8_t>(c.k);
  t->rx[i] = c.rx;
  t->ry[i] = c.ry;
  t->wx[i] = c.wx;
  t->wy[i] = c.wy;
  t->pa[i] = c.pa;
  t->pb[i] = c.pb;
  t->pc[i] = c.pc;
  t->zr[i] = c.zr;
  t->ux[i] = c.ux;
  t->uy[i] = c.uy;
  t->e2[i] = c.e2;
  t->conf[i] = static_cast<uint8_t>(c.conf);
  if (t->count == kPairSlots) {
    pair_table_evaluate<kPose>(t, sr_m, sr_rel, sb2, pose);
    pair_table_take(t, sc, u, best_d2, best_e2, best_pair);
  }
}

/// PairTable: evaluates and gates what waits.
template <bool kPose>
PS_HD_INLINE void pair_table_finish(PairTable* t, const ScanContext& sc, const UpdateParams& u,
                                    float sr_m, float sr_rel, float sb2, const PoseTerm* pose,
                                    float* best_d2, float* best_e2, int32_t* best_pair) {
  pair_table_evaluate<kPose>(t, sr_m, sr_rel, sb2, pose);
  pair_table_take(t, sc, u, best_d2, best_e2, best_pair);
}

/// The pair table of the CUDA backend: each candidate is evaluated and gated as it is found, and
/// only a kept entry's outputs are stored. Nothing waits, so neither the inputs nor the rejected
/// candidates take a row. On the GPU the table lives in local memory, where every word a warp
/// touches is a cache line of its own: PairTable's 35 words per candidate (inputs, outputs and a
/// move down to the gated rows) kept 8 % of the update's local accesses in L1 (ncu,
/// docs/performance.md); here a kept entry is written once, 7-16 words. The association is
/// PairTable's to the bit: pair_evaluate is pure, gating runs in discovery order either way
/// (tests/estimator/test_association.cpp compares the two).
struct LeanPairTable {
  int32_t gated;
  int32_t run_j;
  int32_t run_first;
  /// Whether the pose terms (nr .. h11) are stored: FastSLAM 2.0 and the residual statistics
  /// read them; otherwise they are left unwritten.
  int32_t pose_terms;
  uint8_t j[kMaxGatedPairs];
  uint8_t k[kMaxGatedPairs];
  float d2[kMaxGatedPairs], det[kMaxGatedPairs];
  float dmx[kMaxGatedPairs], dmy[kMaxGatedPairs];
  float qa[kMaxGatedPairs], qb[kMaxGatedPairs], qc[kMaxGatedPairs];
  float nr[kMaxGatedPairs], nb[kMaxGatedPairs], sa[kMaxGatedPairs], sb[kMaxGatedPairs];
  float sc[kMaxGatedPairs];
  float h00[kMaxGatedPairs], h01[kMaxGatedPairs], h10[kMaxGatedPairs], h11[kMaxGatedPairs];
};

/// LeanPairTable: evaluates and gates the candidate now (the series, then atan2 where it does
/// not apply, as pair_table_evaluate).
template <bool kPose>
PS_HD_INLINE void pair_table_add(LeanPairTable* t, const PairCandidate& c, const ScanContext& sc,
                                 const UpdateParams& u, float sr_m, float sr_rel, float sb2,
                                 const PoseTerm* pose, float* best_d2, float* best_e2,
                                 int32_t* best_pair) {
  const Sym2 pk{c.pa, c.pb, c.pc};
  PairEval e = pair_evaluate<false, kPose>(c.rx, c.ry, c.wx, c.wy, pk, c.zr, c.ux, c.uy, sr_m,
                                           sr_rel, sb2, pose);
  if (e.state == 2) {
    e = pair_evaluate<true, kPose>(c.rx, c.ry, c.wx, c.wy, pk, c.zr, c.ux, c.uy, sr_m, sr_rel, sb2,
                                   pose);
  }
  const GateInfo gi{c.j, e.state != 0 ? 1 : 0, e.d2, c.e2, c.conf};
  const int32_t row = pair_gate_one(t, &t->gated, gi, sc, u, best_d2, best_e2, best_pair);
  if (row < 0) return;
  t->j[row] = static_cast<uint8_t>(c.j);
  t->k[row] = static_cast<uint8_t>(c.k);
  pair_table_store(t, row, e, t->pose_terms != 0);
}

/// LeanPairTable: nothing waits.
template <bool kPose>
PS_HD_INLINE void pair_table_finish(LeanPairTable*, const ScanContext&, const UpdateParams&, float,
                                    float, float, const PoseTerm*, float*, float*, int32_t*) {}

PS_HD_INLINE void pair_table_init(PairTable* t, bool) {
  t->count = 0;
  t->gated = 0;
  t->run_j = -1;
  t->run_first = 0;
}

PS_HD_INLINE void pair_table_init(LeanPairTable* t, bool pose_terms) {
  t->gated = 0;
  t->run_j = -1;
  t->run_first = 0;
  t->pose_terms = pose_terms ? 1 : 0;
}

// ---------------------------------------------------------------------------------------------
// Pose terms of a scan's matches
// ---------------------------------------------------------------------------------------------

/// What one particle's matched observations say about its pose (x, y, theta), to first order:
/// with J the Jacobian of a match's (range, bearing) with respect to the robot pose and nu its
/// innovation, A = sum J^T S^-1 J (the information) and b = sum J^T S^-1 nu (the pull). Besides,
/// per component (range r, bearing b), the terms that give the normalised squared residuals after
/// the least-squares pose correction delta = A^-1 b: c = sum nu^2 / S_cc, g = sum J_c^T nu / S_cc,
/// G = sum J_c^T J_c / S_cc, so that sum (nu - J_c delta)^2 / S_cc = c - 2 g.delta + delta^T G
/// delta. Symmetric 3x3 matrices are stored as (00, 01, 02, 11, 12, 22).
struct PoseInfo {
  float q;  ///< sum of nu^T S^-1 nu
  float a[6], b[3];
  float cr, gr[3], g2r[6];
  float cb, gb[3], g2b[6];
};

PS_HD_INLINE void pose_info_clear(PoseInfo* pi) {
  for (int32_t i = 0; i < 6; ++i) pi->a[i] = pi->g2r[i] = pi->g2b[i] = 0.0f;
  for (int32_t i = 0; i < 3; ++i) pi->b[i] = pi->gr[i] = pi->gb[i] = 0.0f;
  pi->cr = pi->cb = 0.0f;
  pi->q = 0.0f;
}

/// Adds u u^T * w to the packed symmetric m.
PS_HD_INLINE void sym3_add_outer(float* m, const float* u, float w) {
  m[0] += w * u[0] * u[0];
  m[1] += w * u[0] * u[1];
  m[2] += w * u[0] * u[2];
  m[3] += w * u[1] * u[1];
  m[4] += w * u[1] * u[2];
  m[5] += w * u[2] * u[2];
}

/// One match: innovation (nr, nb), its S, the landmark Jacobian h, and d(scanner)/d(heading)
/// (dsx, dsy). The pose Jacobian is -h for the position (the observation depends on landmark
/// minus scanner) and -h (dsx, dsy) - (0, 1) for the heading.
PS_HD_INLINE void pose_info_add(PoseInfo* pi, float nr, float nb, const Sym2& s, const Mat2& h,
                                float dsx, float dsy) {
  const float jr[3] = {-h.m00, -h.m01, -(h.m00 * dsx + h.m01 * dsy)};
  const float jb[3] = {-h.m10, -h.m11, -(h.m10 * dsx + h.m11 * dsy) - 1.0f};
  const float d = det(s);
  const float inv = d > 0.0f ? 1.0f / d : 0.0f;
  const Sym2 si{s.c * inv, -s.b * inv, s.a * inv};
  // A += J^T S^-1 J = si.a jr jr^T + si.b (jr jb^T + jb jr^T) + si.c jb jb^T
  sym3_add_outer(pi->a, jr, si.a);
  sym3_add_outer(pi->a, jb, si.c);
  pi->a[0] += 2.0f * si.b * jr[0] * jb[0];
  pi->a[1] += si.b * (jr[0] * jb[1] + jb[0] * jr[1]);
  pi->a[2] += si.b * (jr[0] * jb[2] + jb[0] * jr[2]);
  pi->a[3] += 2.0f * si.b * jr[1] * jb[1];
  pi->a[4] += si.b * (jr[1] * jb[2] + jb[1] * jr[2]);
  pi->a[5] += 2.0f * si.b * jr[2] * jb[2];
  // b += J^T S^-1 nu
  const float wr = si.a * nr + si.b * nb;
  const float wb = si.b * nr + si.c * nb;
  pi->q += nr * wr + nb * wb;
  for (int32_t i = 0; i < 3; ++i) pi->b[i] += jr[i] * wr + jb[i] * wb;
  const float ir = s.a > 0.0f ? 1.0f / s.a : 0.0f;
  const float ib = s.c > 0.0f ? 1.0f / s.c : 0.0f;
  pi->cr += nr * nr * ir;
  pi->cb += nb * nb * ib;
  for (int32_t i = 0; i < 3; ++i) {
    pi->gr[i] += jr[i] * nr * ir;
    pi->gb[i] += jb[i] * nb * ib;
  }
  sym3_add_outer(pi->g2r, jr, ir);
  sym3_add_outer(pi->g2b, jb, ib);
}

/// Solves the packed symmetric positive-definite m x = v by Cholesky. @return false when m is
/// not positive definite (fewer than three independent pose directions observed).
PS_HD_INLINE bool sym3_solve(const float* m, const float* v, float* x) {
  const float l00 = m[0];
  if (!(l00 > 0.0f)) return false;
  const float r00 = sqrtf(l00);
  const float l10 = m[1] / r00;
  const float l20 = m[2] / r00;
  const float d1 = m[3] - l10 * l10;
  if (!(d1 > 0.0f)) return false;
  const float r11 = sqrtf(d1);
  const float l21 = (m[4] - l20 * l10) / r11;
  const float d2 = m[5] - l20 * l20 - l21 * l21;
  if (!(d2 > 0.0f)) return false;
  const float r22 = sqrtf(d2);
  const float y0 = v[0] / r00;
  const float y1 = (v[1] - l10 * y0) / r11;
  const float y2 = (v[2] - l20 * y0 - l21 * y1) / r22;
  x[2] = y2 / r22;
  x[1] = (y1 - l21 * x[2]) / r11;
  x[0] = (y0 - l10 * x[1] - l20 * x[2]) / r00;
  return true;
}

/// d^T m d for packed symmetric m.
PS_HD_INLINE float sym3_quad(const float* m, const float* d) {
  return m[0] * d[0] * d[0] + m[3] * d[1] * d[1] + m[5] * d[2] * d[2] +
         2.0f * (m[1] * d[0] * d[1] + m[2] * d[0] * d[2] + m[4] * d[1] * d[2]);
}

/// The normalised squared range and bearing residuals after the least-squares pose correction,
/// into st (matches, innov_range2, innov_bearing2): free of the particle's own pose error, so the
/// noise adaptation sees the measurement noise and not the spread of the particle cloud. With
/// fewer than 3 matches (or a degenerate geometry) nothing can be separated: matches = 0.
PS_HD_INLINE void pose_info_residuals(const PoseInfo& pi, int32_t matches,
                                      ParticleUpdateStats* st) {
  float delta[3];
  if (matches < 3 || !sym3_solve(pi.a, pi.b, delta)) {
    st->matches = 0;
    st->innov_range2 = 0.0f;
    st->innov_bearing2 = 0.0f;
    return;
  }
  const float rr = pi.cr -
                   2.0f * (pi.gr[0] * delta[0] + pi.gr[1] * delta[1] + pi.gr[2] * delta[2]) +
                   sym3_quad(pi.g2r, delta);
  const float rb = pi.cb -
                   2.0f * (pi.gb[0] * delta[0] + pi.gb[1] * delta[1] + pi.gb[2] * delta[2]) +
                   sym3_quad(pi.g2b, delta);
  st->matches = static_cast<uint16_t>(matches);
  st->innov_range2 = rr > 0.0f ? rr : 0.0f;
  st->innov_bearing2 = rb > 0.0f ? rb : 0.0f;
}

/// FastSLAM 2.0's proposal for a particle's pose offset from its prior mean: the motion prior
/// N(0, Q) (world frame) combined with the matches' information A and pull b (PoseInfo, at the
/// prior mean). Sigma = (Q^-1 + A)^-1 = (I + Q A)^-1 Q (no inverse of Q, which is singular when
/// the robot stands still), mean = Sigma b; log det(I + Q A) and b^T Sigma b go into the weight.
struct Proposal {
  float cov[6];  ///< Sigma, packed xx xy xt yy yt tt
  float mean[3];
  float log_det_m;
  float b_sigma_b;
};

PS_HD_INLINE Proposal fs2_proposal(const float* q, const PoseInfo& pi) {
  const float qm[3][3] = {{q[0], q[1], q[2]}, {q[1], q[3], q[4]}, {q[2], q[4], q[5]}};
  const float am[3][3] = {
      {pi.a[0], pi.a[1], pi.a[2]}, {pi.a[1], pi.a[3], pi.a[4]}, {pi.a[2], pi.a[4], pi.a[5]}};
  float m[3][3];
  for (int32_t i = 0; i < 3; ++i) {
    for (int32_t j = 0; j < 3; ++j) {
      m[i][j] =
          (i == j ? 1.0f : 0.0f) + qm[i][0] * am[0][j] + qm[i][1] * am[1][j] + qm[i][2] * am[2][j];
    }
  }
  // M^-1 from the cofactors. det M >= 1 in exact arithmetic (Q, A positive semidefinite).
  const float c00 = m[1][1] * m[2][2] - m[1][2] * m[2][1];
  const float c01 = m[1][2] * m[2][0] - m[1][0] * m[2][2];
  const float c02 = m[1][0] * m[2][1] - m[1][1] * m[2][0];
  const float dm = m[0][0] * c00 + m[0][1] * c01 + m[0][2] * c02;
  Proposal pr;
  if (!(dm > 0.0f)) {  // numerically broken: the prior alone
    for (int32_t i = 0; i < 6; ++i) pr.cov[i] = q[i];
    pr.mean[0] = pr.mean[1] = pr.mean[2] = 0.0f;
    pr.log_det_m = 0.0f;
    pr.b_sigma_b = 0.0f;
    return pr;
  }
  const float id = 1.0f / dm;
  const float inv[3][3] = {{c00 * id, (m[0][2] * m[2][1] - m[0][1] * m[2][2]) * id,
                            (m[0][1] * m[1][2] - m[0][2] * m[1][1]) * id},
                           {c01 * id, (m[0][0] * m[2][2] - m[0][2] * m[2][0]) * id,
                            (m[0][2] * m[1][0] - m[0][0] * m[1][2]) * id},
                           {c02 * id, (m[0][1] * m[2][0] - m[0][0] * m[2][1]) * id,
                            (m[0][0] * m[1][1] - m[0][1] * m[1][0]) * id}};
  float sg[3][3];
  for (int32_t i = 0; i < 3; ++i) {
    for (int32_t j = 0; j < 3; ++j) {
      sg[i][j] = inv[i][0] * qm[0][j] + inv[i][1] * qm[1][j] + inv[i][2] * qm[2][j];
    }
  }
  pr.cov[0] = sg[0][0];
  pr.cov[1] = 0.5f * (sg[0][1] + sg[1][0]);
  pr.cov[2] = 0.5f * (sg[0][2] + sg[2][0]);
  pr.cov[3] = sg[1][1];
  pr.cov[4] = 0.5f * (sg[1][2] + sg[2][1]);
  pr.cov[5] = sg[2][2];
  const float* c = pr.cov;
  pr.mean[0] = c[0] * pi.b[0] + c[1] * pi.b[1] + c[2] * pi.b[2];
  pr.mean[1] = c[1] * pi.b[0] + c[3] * pi.b[1] + c[4] * pi.b[2];
  pr.mean[2] = c[2] * pi.b[0] + c[4] * pi.b[1] + c[5] * pi.b[2];
  pr.b_sigma_b = pi.b[0] * pr.mean[0] + pi.b[1] * pr.mean[1] + pi.b[2] * pr.mean[2];
  pr.log_det_m = ps_log(dm);
  return pr;
}

/// The offset drawn from the proposal: mean + L z (L the Cholesky factor of Sigma; directions in
/// which Sigma has no spread, for instance no motion at all, get none).
PS_HD_INLINE void fs2_draw(const Proposal& pr, const NormalQuad& z, float* delta) {
  sym3_chol_apply(pr.cov, z.n, delta);
  for (int32_t i = 0; i < 3; ++i) delta[i] += pr.mean[i];
}

/// Bit r: recall entry r is in the particle's map.
using RecallMask = uint64_t;
static_assert(kMaxRecall <= 64, "recall entries are a 64-bit mask");

/// Which entries of the recall list the particle already carries (same uid).
template <typename P>
PS_HD_INLINE RecallMask recall_present(const P& p, const RecallList& rl) {
  RecallMask m = 0;
  for (int32_t r = 0; r < rl.count; ++r) {
    bool found = false;
    for (int32_t k = 0; k < p.n; ++k) found = found | (p.uid[k] == rl.uid[r]);
    m |= static_cast<RecallMask>(found) << r;
  }
  return m;
}

/// The recall entry, not in `present`, that explains observation j best: inside the association
/// gate (any distance for a known id equal to the entry's), least Mahalanobis distance, lowest
/// index among equals. @return its index with its evaluation in *ev, or -1.
PS_HD_INLINE int32_t recall_best(const SensorPose& sp, const ScanContext& sc, int32_t j,
                                 const UpdateParams& u, RecallMask present, PairEval* ev) {
  const RecallList& rl = sc.recall;
  const float sb2 = u.sigma_bearing_rad * u.sigma_bearing_rad;
  const float bound =
      u.new_d2 * (observation_range_var(u.sigma_range_m, u.sigma_range_rel, sc.range_m[j]) +
                  sc.range_m[j] * sc.range_m[j] * sb2);
  int32_t best = -1;
  float best_d2 = 3.0e38f;
  for (int32_t r = 0; r < rl.count; ++r) {
    if ((present >> r) & 1u) continue;
    const bool by_id = sc.known_id[j] >= 0;
    if (by_id && rl.id[r] != sc.known_id[j]) continue;
    const float wx = rl.x_m[r] - sp.x_m;
    const float wy = rl.y_m[r] - sp.y_m;
    const float lrx = sp.c * wx + sp.s * wy;
    const float lry = -sp.s * wx + sp.c * wy;
    // The Euclidean pre-test of the association (near_mask): cannot be within new_d2 otherwise.
    const float ox = lrx - sc.cx_m[j];
    const float oy = lry - sc.cy_m[j];
    const float e2 = ox * ox + oy * oy;
    const float reach = bound + u.new_d2 * (rl.pxx[r] + rl.pyy[r]);
    if (!by_id && e2 > (reach > u.same_pole2 ? reach : u.same_pole2)) continue;
    const PairEval e =
        pair_evaluate<true>(lrx, lry, wx, wy, Sym2{rl.pxx[r], rl.pxy[r], rl.pyy[r]}, sc.range_m[j],
                            sc.ux[j], sc.uy[j], u.sigma_range_m, u.sigma_range_rel, sb2);
    if (e.state == 0 || (!by_id && !(e.d2 < u.gate_d2) && !(e2 < u.same_pole2))) continue;
    if (e.d2 < best_d2) {
      best_d2 = e.d2;
      best = r;
      *ev = e;
    }
  }
  return best;
}

/// What an observation at range r that no landmark explains is charged: `constant` (the
/// configured new-landmark or ambiguous-band factor), or under new_landmark_margin > 0 log N at
/// the new-landmark gate for the observation's own noise R = diag(sd_r^2, r^2 sd_b^2), less the
/// margin.
PS_HD_INLINE float unexplained_log_lik(const UpdateParams& u, float sr_m, float sr_rel, float sb2,
                                       float r, float constant) {
  if (!(u.new_margin > 0.0f)) return constant;
  const float det_r = observation_range_var(sr_m, sr_rel, r) * r * r * sb2;
  return -0.5f * u.new_d2 - 1.8378770664093453f - 0.5f * ps_log(det_r) - u.new_margin;
}

/// Association, EKF updates, weight and landmark bookkeeping for one particle.
///
/// Association is maximum likelihood per observation with a Mahalanobis gate, resolved
/// greedily over all (observation, landmark) pairs in increasing distance so that each landmark
/// explains at most one observation per scan. An observation farther than `new_d2` from every
/// landmark starts a new one (weight factor exp(new_log_lik)); one in the band between the gate
/// and `new_d2`, or one that lost its landmark to a closer observation, changes nothing but
/// the weight (exp(unmatched_log_lik)). Landmarks expected in view but not seen count a miss.
///
/// c, s: cos and sin of the particle's heading (the CPU backend computes them for many
/// particles in one vectorised loop; fastslam1_update_particle below computes its own).
///
/// Table: PairTable (candidates evaluated in batches: the CPU's vector loops) or LeanPairTable
/// (one at a time, only kept entries stored: the GPU's local memory); the same result.
template <bool kFs2, typename Table = PairTable, typename P = Particle>
PS_HD_INLINE void fastslam_update_oriented(P* p, float c_robot, float s_robot,
                                           const ScanContext& sc, const UpdateParams& u,
                                           uint32_t index, ParticleUpdateStats* st) {
  // Everything below is relative to the scanner, where the observations were taken. (FastSLAM
  // 2.0 moves the particle once its pose is drawn: then these are set again.)
  SensorPose sp = sensor_pose(p->pose, c_robot, s_robot, u);
  Pose2 pose{sp.x_m, sp.y_m, 0.0f};  // heading only through (c, s)
  float c = sp.c;
  float s = sp.s;
  // d(scanner position)/d(robot heading): R'(theta) m.
  const float dsx = -s_robot * u.mount_x_m - c_robot * u.mount_y_m;
  const float dsy = c_robot * u.mount_x_m - s_robot * u.mount_y_m;
  // FastSLAM 2.0: the motion prior in the world frame, Q_w = T Q_r T^T, T = diag(R(theta), 1).
  PoseTerm prior{};
  if (kFs2) {
    const float* q = sc.motion_cov;
    const float a00 =
        c_robot * c_robot * q[0] - 2.0f * c_robot * s_robot * q[1] + s_robot * s_robot * q[3];
    const float a01 =
        c_robot * s_robot * (q[0] - q[3]) + (c_robot * c_robot - s_robot * s_robot) * q[1];
    const float a11 =
        s_robot * s_robot * q[0] + 2.0f * c_robot * s_robot * q[1] + c_robot * c_robot * q[3];
    prior.q[0] = a00;
    prior.q[1] = a01;
    prior.q[2] = c_robot * q[2] - s_robot * q[4];
    prior.q[3] = a11;
    prior.q[4] = s_robot * q[2] + c_robot * q[4];
    prior.q[5] = q[5];
    prior.dsx = dsx;
    prior.dsy = dsy;
  }
  const float sr_m = u.sigma_range_m;  // range sd sr_m + sr_rel r (observation_range_var)
  const float sr_rel = u.sigma_range_rel;
  const float sb2 = u.sigma_bearing_rad * u.sigma_bearing_rad;
  const int32_t n0 = p->n;

  // Landmarks in the robot frame, once per landmark (shared by all observations), padded to a
  // multiple of four for near_mask.
  float rx[kLandmarkLanes];
  float ry[kLandmarkLanes];
  float tr_p[kLandmarkLanes];
  for (int32_t k = 0; k < n0; ++k) {
    const float dx = p->lx[k] - pose.x_m;
    const float dy = p->ly[k] - pose.y_m;
    rx[k] = c * dx + s * dy;
    ry[k] = -s * dx + c * dy;
    tr_p[k] = u.new_d2 * (p->pxx[k] + p->pyy[k]);
  }
  for (int32_t k = n0; k < mask_padded(n0); ++k) {
    rx[k] = kFarPaddingM;
    ry[k] = kFarPaddingM;
    tr_p[k] = 0.0f;
  }

  // Candidate pairs. A Euclidean pre-test skips the full prediction: the Mahalanobis distance is
  // at least |offset|^2 / trace(S_world) with trace(S_world) = trace(P) + sr^2 + r^2 sb2, so a
  // pair failing it cannot be within new_d2. Candidates are evaluated in batches (PairTable),
  // in discovery order: observation by observation, landmarks by increasing slot. At most
  // kPairsPerObservation of each observation stay gated, so the gated entries never exceed
  // kMaxGatedPairs and a full table always has kPairWait free slots after pair_table_take.
  Table pt;
  pair_table_init(&pt, kFs2 || u.residual_stats != 0);
  float best_d2[kMaxObservations];      // over all evaluated landmarks: decides "new landmark"
  float best_e2[kMaxObservations];      // the same in squared metres
  int32_t best_pair[kMaxObservations];  // the gated pair of least d2 (first of equals), or -1
  for (int32_t j = 0; j < sc.count; ++j) {
    best_d2[j] = 3.0e38f;
    best_e2[j] = 3.0e38f;
    best_pair[j] = -1;
    LandmarkMask cand = 0;
    if (sc.known_id[j] >= 0) {
      for (int32_t k = 0; k < n0; ++k) {
        cand |= static_cast<LandmarkMask>(p->id[k] == sc.known_id[j]) << k;
      }
    } else {
      // Within reach of new_d2, or of same_pole_m.
      const float bound = u.new_d2 * (observation_range_var(sr_m, sr_rel, sc.range_m[j]) +
                                      sc.range_m[j] * sc.range_m[j] * sb2);
      cand = near_mask(rx, ry, tr_p, n0, sc.cx_m[j], sc.cy_m[j],
                       bound > u.same_pole2 ? bound : u.same_pole2);
    }
    if (cand == 0) continue;
    const float ux = sc.ux[j];
    const float uy = sc.uy[j];
    while (cand != 0) {
      const int32_t k = mask_lowest(cand);  // increasing k: the discovery order
      cand &= cand - 1;
      const float ox = rx[k] - sc.cx_m[j];
      const float oy = ry[k] - sc.cy_m[j];
      const PairCandidate cand_jk{j,
                                  k,
                                  rx[k],
                                  ry[k],
                                  p->lx[k] - pose.x_m,
                                  p->ly[k] - pose.y_m,
                                  p->pxx[k],
                                  p->pxy[k],
                                  p->pyy[k],
                                  sc.range_m[j],
                                  ux,
                                  uy,
                                  ox * ox + oy * oy,
                                  p->seen[k] >= u.confirm_seen ? 1 : 0};
      pair_table_add<kFs2>(&pt, cand_jk, sc, u, sr_m, sr_rel, sb2, &prior, best_d2, best_e2,
                           best_pair);
    }
  }
  pair_table_finish<kFs2>(&pt, sc, u, sr_m, sr_rel, sb2, &prior, best_d2, best_e2, best_pair);
  const int32_t pairs = pt.gated;

  // Greedy one-to-one assignment over all pairs in increasing distance (ties: discovery
  // order). When the observations' nearest landmarks are all different, the greedy pass gives
  // each observation its nearest (the first pair taken for any observation is its best, and no
  // other observation can have claimed that landmark), so the sort is only needed on a conflict.
  int32_t assigned[kMaxObservations];  // pair index, or -1
  LandmarkMask claimed = 0;
  bool conflict = false;
  for (int32_t j = 0; j < sc.count; ++j) {
    const int32_t e = best_pair[j];
    assigned[j] = e;
    const LandmarkMask b = e >= 0 ? mask_bit(pt.k[e >= 0 ? e : 0]) : 0;
    conflict = conflict | ((claimed & b) != 0);
    claimed |= b;
  }
  if (conflict) {
    uint8_t order[kMaxGatedPairs];
    for (int32_t i = 0; i < pairs; ++i) {
      int32_t at = i;
      while (at > 0 && pt.d2[order[at - 1]] > pt.d2[i]) {
        order[at] = order[at - 1];
        --at;
      }
      order[at] = static_cast<uint8_t>(i);
    }
    for (int32_t j = 0; j < sc.count; ++j) assigned[j] = -1;
    claimed = 0;
    for (int32_t i = 0; i < pairs; ++i) {
      const int32_t e = order[i];
      if (assigned[pt.j[e]] >= 0 || (claimed & mask_bit(pt.k[e])) != 0) continue;
      assigned[pt.j[e]] = e;
      claimed |= mask_bit(pt.k[e]);
    }
  }

  // EKF update of each match, in observation order. The Gaussian normalisers are multiplied (in
  // double: 8 determinants of ~1e-9 underflow a float) so one logarithm serves all matches.
  float log_w = p->log_w;
  float d2_sum = 0.0f;
  double det_prod = 1.0;
  int32_t matches = 0;
  PoseInfo info;
  pose_info_clear(&info);
  if (kFs2) {
    // The matches' information about the pose at the prior mean (S without the pose term), then
    // the proposal, the weight and the draw; the landmarks are updated from the drawn pose.
    for (int32_t j = 0; j < sc.count; ++j) {
      if (assigned[j] < 0) continue;
      const int32_t e = assigned[j];
      const Sym2 sl{pt.sa[e], pt.sb[e], pt.sc[e]};
      det_prod *= static_cast<double>(det(sl));
      pose_info_add(&info, pt.nr[e], pt.nb[e], sl, Mat2{pt.h00[e], pt.h01[e], pt.h10[e], pt.h11[e]},
                    dsx, dsy);
      ++matches;
    }
    const Proposal prop = fs2_proposal(prior.q, info);
    if (matches > 0) {
      // log N(nu; 0, S_blockdiag + J Q J^T) of all matches together (Woodbury and the
      // determinant lemma: -0.5 (q - b^T Sigma b) - 0.5 log det S - 0.5 log det(I + Q A)).
      log_w += -0.5f * (info.q - prop.b_sigma_b) -
               1.8378770664093453f * static_cast<float>(matches) -
               0.5f * static_cast<float>(ps_log_d(det_prod)) - 0.5f * prop.log_det_m;
    }
    const NormalQuad z =
        rng_normals4(RngKey{sc.rng_seed, sc.rng_step, index, RngStream::kProposal}, 0);
    float delta[3];
    fs2_draw(prop, z, delta);
    Pose2 drawn;
    drawn.x_m = p->pose.x_m + delta[0];
    drawn.y_m = p->pose.y_m + delta[1];
    drawn.theta_rad = wrap_angle(p->pose.theta_rad + delta[2]);
    p->pose = drawn;
    float sn;
    float cs;
    ps_sincos(drawn.theta_rad, &sn, &cs);
    sp = sensor_pose(drawn, cs, sn, u);
    pose = Pose2{sp.x_m, sp.y_m, 0.0f};
    c = sp.c;
    s = sp.s;
    for (int32_t j = 0; j < sc.count; ++j) {
      if (assigned[j] < 0) continue;
      const int32_t k = pt.k[assigned[j]];
      const float wx = p->lx[k] - pose.x_m;
      const float wy = p->ly[k] - pose.y_m;
      const PairEval ev = pair_evaluate<true>(c * wx + s * wy, -s * wx + c * wy, wx, wy,
                                              Sym2{p->pxx[k], p->pxy[k], p->pyy[k]}, sc.range_m[j],
                                              sc.ux[j], sc.uy[j], sr_m, sr_rel, sb2);
      if (ev.state != 0) {
        p->lx[k] += ev.dmx;
        p->ly[k] += ev.dmy;
        p->pxx[k] = ev.post.a;
        p->pxy[k] = ev.post.b;
        p->pyy[k] = ev.post.c;
      }
      p->seen[k] += 1;
      p->misses[k] = 0;
      p->last_seen[k] = sc.scan_index;
    }
    pose_info_residuals(info, matches, st);
  } else {
    for (int32_t j = 0; j < sc.count; ++j) {
      if (assigned[j] < 0) continue;
      const int32_t e = assigned[j];
      const int32_t k = pt.k[e];
      d2_sum += pt.d2[e];
      det_prod *= static_cast<double>(pt.det[e]);
      if (u.residual_stats != 0) {
        pose_info_add(&info, pt.nr[e], pt.nb[e], Sym2{pt.sa[e], pt.sb[e], pt.sc[e]},
                      Mat2{pt.h00[e], pt.h01[e], pt.h10[e], pt.h11[e]}, dsx, dsy);
      }
      ++matches;
      p->lx[k] += pt.dmx[e];
      p->ly[k] += pt.dmy[e];
      p->pxx[k] = pt.qa[e];
      p->pxy[k] = pt.qb[e];
      p->pyy[k] = pt.qc[e];
      p->seen[k] += 1;
      p->misses[k] = 0;
      p->last_seen[k] = sc.scan_index;
    }
    pose_info_residuals(info, u.residual_stats != 0 ? matches : 0, st);
    if (matches > 0) {
      // sum of gaussian_log_likelihood(d2_i, det_i) over the matches
      log_w += -0.5f * d2_sum - 1.8378770664093453f * static_cast<float>(matches) -
               0.5f * static_cast<float>(ps_log_d(det_prod));
    }
  }

  // Expected but not seen: count a miss; remove landmarks that keep failing to appear.
  // (Before new landmarks are added: new ones and evicted slots are never "missed".) Highest
  // slot first, so a removal only moves slots already visited.
  int32_t in_view[kLandmarkLanes];
  for (int32_t k = 0; k < n0; ++k) in_view[k] = sensor_expects(rx[k], ry[k], u) ? -1 : 0;
  for (int32_t k = n0; k < mask_padded(n0); ++k) in_view[k] = 0;
  LandmarkMask visible = flags_mask(in_view, n0);  // kept in step with removals below
  LandmarkMask expected = visible & ~claimed;      // in view, not matched this scan
  while (expected != 0) {
    const int32_t k = mask_highest(expected);
    expected &= ~mask_bit(k);
    p->misses[k] += 1;
    const bool tentative = p->seen[k] < u.confirm_seen;
    if ((tentative && p->misses[k] >= u.tentative_max_misses) ||
        p->misses[k] >= u.confirmed_max_misses) {
      particle_remove_landmark(p, k);
      visible = mask_remove_slot(visible, k);
    }
  }

  // Observations without a landmark: a site landmark restored, a new landmark, or only a weight
  // penalty.
  bool map_locked = false;  // full, nothing evictable: so for the rest of this scan
  RecallMask present = 0;   // recall entries this particle carries (by uid)
  bool present_known = false;
  for (int32_t j = 0; j < sc.count; ++j) {
    if (assigned[j] >= 0) continue;
    bool create;
    if (sc.known_id[j] >= 0) {
      create = true;
      for (int32_t k = 0; k < p->n; ++k) {
        if (p->id[k] == sc.known_id[j]) create = false;
      }
    } else {
      // Far from every landmark in both senses: a pole within same_pole_m is this one.
      create = (best_d2[j] >= u.new_d2) & (best_e2[j] >= u.same_pole2);
    }
    if (!create) {
      log_w += unexplained_log_lik(u, sr_m, sr_rel, sb2, sc.range_m[j], u.unmatched_log_lik);
      continue;
    }
    // A pole of the site map that this particle does not carry (it was evicted, or this
    // particle's line never had it): when the observation falls inside its gate it is the same
    // pole seen again, so the particle is weighed against it (the loop closes) and takes it back.
    int32_t r = -1;
    PairEval ev{};
    if (sc.recall.count > 0) {
      if (!present_known) {
        present = recall_present(*p, sc.recall);
        present_known = true;
      }
      r = recall_best(sp, sc, j, u, present, &ev);
    }
    // log N(nu; 0, S) with the shared logarithm (the same bits on both backends).
    log_w += r >= 0 ? -0.5f * ev.d2 - 1.8378770664093453f - 0.5f * ps_log(ev.det)
                    : unexplained_log_lik(u, sr_m, sr_rel, sb2, sc.range_m[j], u.new_log_lik);
    if (map_locked) {
      // particle_new_slot would say -1 again: what is left are confirmed slots and this scan's
      // (never evicted), and a drop changes neither.
      st->map_full_drops++;
      continue;
    }
    const int32_t k = particle_new_slot(p, sc.scan_index, visible, u, st);
    if (k < 0) {
      map_locked = true;
      continue;
    }
    if (r >= 0) {
      const RecallList& rl = sc.recall;
      particle_set_landmark(p, k, rl.x_m[r] + ev.dmx, rl.y_m[r] + ev.dmy, ev.post.a, ev.post.b,
                            ev.post.c, sc.scan_index, rl.id[r], rl.uid[r]);
      p->seen[k] = rl.seen[r] + 1;
      present |= RecallMask{1} << r;
      st->recalled++;
      continue;
    }
    float lx;
    float ly;
    Mat2 g;
    // World direction of the observation from the angle sums (the heading's cos and sin are at
    // hand): no sincos per new landmark.
    invert_observation_dir(pose, sc.range_m[j], c * sc.ux[j] - s * sc.uy[j],
                           s * sc.ux[j] + c * sc.uy[j], &lx, &ly, &g);
    const Sym2 pk =
        congruence(g, Sym2{observation_range_var(sr_m, sr_rel, sc.range_m[j]), 0.0f, sb2});
    particle_set_landmark(p, k, lx, ly, pk.a, pk.b, pk.c, sc.scan_index, sc.known_id[j],
                          landmark_uid(sc.scan_index, j));
  }
  p->log_w = log_w;
}

/// FastSLAM 1.0's update of one particle whose heading has cosine c and sine s.
template <typename Table = PairTable, typename P = Particle>
PS_HD_INLINE void fastslam1_update_oriented(P* p, float c, float s, const ScanContext& sc,
                                            const UpdateParams& u, ParticleUpdateStats* st) {
  fastslam_update_oriented<false, Table, P>(p, c, s, sc, u, 0u, st);
}

/// FastSLAM 2.0's update of particle `index` (its pose draw is keyed by sc.rng_seed, rng_step and
/// the index) whose heading has cosine c and sine s.
template <typename Table = PairTable, typename P = Particle>
PS_HD_INLINE void fastslam2_update_oriented(P* p, float c, float s, const ScanContext& sc,
                                            const UpdateParams& u, uint32_t index,
                                            ParticleUpdateStats* st) {
  fastslam_update_oriented<true, Table, P>(p, c, s, sc, u, index, st);
}

template <typename Table = PairTable, typename P = Particle>
PS_HD_INLINE void fastslam1_update_particle(P* p, const ScanContext& sc, const UpdateParams& u,
                                            ParticleUpdateStats* st) {
  float s;
  float c;
  ps_sincos(p->pose.theta_rad, &s, &c);
  fastslam1_update_oriented<Table, P>(p, c, s, sc, u, st);
}

template <typename Table = PairTable, typename P = Particle>
PS_HD_INLINE void fastslam2_update_particle(P* p, const ScanContext& sc, const UpdateParams& u,
                                            uint32_t index, ParticleUpdateStats* st) {
  float s;
  float c;
  ps_sincos(p->pose.theta_rad, &s, &c);
  fastslam2_update_oriented<Table, P>(p, c, s, sc, u, index, st);
}

// ---------------------------------------------------------------------------------------------
// Thesis measurement update (one particle), sections 3.3 and 3.4 of the thesis
// ---------------------------------------------------------------------------------------------

/// Euclidean-gated association (first landmark within the gate, in map order, as the thesis's
/// Algorithm 3.3), running-mean landmark update, Gaussian weight over the arccos bearing
/// difference and the range difference, and seen-count/last-seen pruning.
///
/// Where this differs from Appendix A (docs/thesis_mode.md): each observation is weighed against
/// the landmark it was associated with (Appendix A paired sorted predictions with observations
/// by index), the prediction uses the landmark before this scan's update (so an observation
/// cannot vouch for itself), a new landmark contributes no factor, and there is no 1e-8 floor
/// (weights are kept as logarithms, which cannot underflow).
///
/// c, s: cos and sin of the particle's heading (as for fastslam1_update_oriented). P: Particle, or
/// ThesisParticle (the same update without the words thesis mode never uses).
template <typename P>
PS_HD_INLINE void thesis_update_oriented(P* p, float c_robot, float s_robot, const ScanContext& sc,
                                         const UpdateParams& u, ParticleUpdateStats* st) {
  const SensorPose sp = sensor_pose(p->pose, c_robot, s_robot, u);
  const Pose2 pose{sp.x_m, sp.y_m, 0.0f};  // heading only through (c, s)
  const float c = sp.c;
  const float s = sp.s;
  const float gate2 = u.thesis_gate_m * u.thesis_gate_m;
  const float sa = u.thesis_sigma_bearing_rad;
  const float sr = u.thesis_sigma_range_m;
  // log(sigma_a sqrt(2 pi)) + log(sigma_r sqrt(2 pi)): the normalisers of the weight formula.
  const float log_norm = u.thesis_log_norm;
  float log_w = p->log_w;

  for (int32_t j = 0; j < sc.count; ++j) {
    const float wx = pose.x_m + c * sc.cx_m[j] - s * sc.cy_m[j];
    const float wy = pose.y_m + s * sc.cx_m[j] + c * sc.cy_m[j];
    int32_t match = -1;
    for (int32_t k = 0; k < p->n; ++k) {
      const float dx = p->lx[k] - wx;
      const float dy = p->ly[k] - wy;
      if (dx * dx + dy * dy <= gate2) {
        match = k;
        break;
      }
    }
    if (match < 0) {
      // The thesis judges no visibility: every slot counts as in view, so only tentative
      // landmarks can be replaced.
      const int32_t k = particle_new_slot(p, sc.scan_index, ~LandmarkMask{0}, u, st);
      if (k >= 0) {
        particle_set_landmark(p, k, wx, wy, 0.0f, 0.0f, 0.0f, sc.scan_index, sc.known_id[j],
                              landmark_uid(sc.scan_index, j));
      }
      continue;
    }
    const int32_t k = match;
    // Predicted range and bearing of the landmark before this sighting. cos/sin of the
    // predicted bearing are the landmark's unit vector in the robot frame, so the thesis's
    // arccos(cos a cos b + sin a sin b) needs no trigonometry but the arccos itself.
    const float dx = p->lx[k] - pose.x_m;
    const float dy = p->ly[k] - pose.y_m;
    const float lrx = c * dx + s * dy;
    const float lry = -s * dx + c * dy;
    const float zr = sqrtf(lrx * lrx + lry * lry);
    if (zr > 1e-6f && zr <= u.max_range_m && lrx >= zr * u.cos_half_fov_exact) {
      const float inv_rb = 1.0f / (zr * sc.range_m[j]);
      float ni = (lrx * sc.cx_m[j] + lry * sc.cy_m[j]) * inv_rb;
      ni = ni > 1.0f ? 1.0f : (ni < -1.0f ? -1.0f : ni);
      const float da = ps_acos(ni) / sa;
      const float dr = (zr - sc.range_m[j]) / sr;
      log_w += -0.5f * (da * da + dr * dr) - log_norm;
    }
    const float cnt = static_cast<float>(p->seen[k]);
    p->lx[k] = (p->lx[k] * cnt + wx) / (cnt + 1.0f);
    p->ly[k] = (p->ly[k] * cnt + wy) / (cnt + 1.0f);
    p->seen[k] += 1;
    p->last_seen[k] = sc.scan_index;
  }
  p->log_w = log_w;

  for (int32_t k = p->n - 1; k >= 0; --k) {
    if (p->seen[k] < u.thesis_prune_min_seen &&
        sc.scan_index - p->last_seen[k] > static_cast<uint32_t>(u.thesis_prune_after)) {
      particle_remove_landmark(p, k);
    }
  }
}

template <typename P>
PS_HD_INLINE void thesis_update_particle(P* p, const ScanContext& sc, const UpdateParams& u,
                                         ParticleUpdateStats* st) {
  float s;
  float c;
  ps_sincos(p->pose.theta_rad, &s, &c);
  thesis_update_oriented(p, c, s, sc, u, st);
}

}  // namespace poleslam::estimator
