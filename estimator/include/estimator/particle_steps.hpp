// estimator/particle_steps.hpp: everything one particle does in one step, as plain
// __host__ __device__ functions. The CPU backend calls them in a loop over particles, the CUDA
// backend calls them from thin kernels; no maths lives anywhere else.
#pragma once

#include <cmath>
#include <cstdint>

#include "estimator/angle.hpp"
#include "estimator/config.hpp"
#include "estimator/hd.hpp"
#include "estimator/landmark_ekf.hpp"
#include "estimator/motion_model.hpp"
#include "estimator/particle.hpp"
#include "estimator/rng.hpp"
#include "estimator/scan_context.hpp"

namespace poleslam::estimator {

// ---------------------------------------------------------------------------------------------
// Motion
// ---------------------------------------------------------------------------------------------

/// Samples the particle's new pose from wheel increments. Thesis mode integrates with the
/// thesis's midpoint formula, fastslam1 with the exact arc; the noise model is the same.
PS_HD_INLINE void particle_predict_wheels(Particle* p, float left_rad, float right_rad,
                                          const RobotGeometry& g, const MotionNoise& noise,
                                          Mode mode, const RngKey& key) {
  const NormalPair q = rng_normals2(key, 0);
  float l;
  float r;
  perturb_wheels(left_rad, right_rad, noise, q.n0, q.n1, &l, &r);
  float ds;
  float dth;
  wheels_to_motion(l, r, g, &ds, &dth);
  p->pose =
      (mode == Mode::kThesis) ? motion_thesis(p->pose, ds, dth) : motion_arc(p->pose, ds, dth);
}

/// Samples the particle's new pose from a body twist held for dt.
PS_HD_INLINE void particle_predict_twist(Particle* p, float v_mps, float w_radps, float dt_s,
                                         const MotionNoise& noise, Mode mode, const RngKey& key) {
  const NormalPair q = rng_normals2(key, 0);
  float v;
  float w;
  perturb_twist(v_mps, w_radps, noise, q.n0, q.n1, &v, &w);
  p->pose = (mode == Mode::kThesis) ? motion_thesis(p->pose, v * dt_s, w * dt_s)
                                    : motion_arc(p->pose, v * dt_s, w * dt_s);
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

/// Slot for a new landmark, or -1 when the policy drops it. `fresh` marks slots touched this
/// scan (never evicted). Eviction picks the tentative landmark with the fewest sightings, then
/// the most misses, then the lowest index: a deterministic choice.
PS_HD_INLINE int32_t particle_new_slot(Particle* p, const uint8_t* fresh, const UpdateParams& u,
                                       ParticleUpdateStats* st) {
  if (p->n < kMaxLandmarks) return p->n++;
  if (u.map_full == MapFullPolicy::kReplaceWeakest) {
    int32_t victim = -1;
    for (int32_t k = 0; k < p->n; ++k) {
      if (fresh[k] || p->seen[k] >= u.confirm_seen) continue;
      if (victim < 0 || p->seen[k] < p->seen[victim] ||
          (p->seen[k] == p->seen[victim] && p->misses[k] > p->misses[victim])) {
        victim = k;
      }
    }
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

/// Association, EKF updates, weight and landmark bookkeeping for one particle.
///
/// Association is maximum likelihood per observation with a Mahalanobis gate, resolved
/// greedily over all (observation, landmark) pairs in increasing distance so that each landmark
/// explains at most one observation per scan. An observation farther than `new_d2` from every
/// landmark starts a new one (weight factor exp(new_log_lik)); one in the band between the gate
/// and `new_d2`, or one that lost its landmark to a closer observation, changes nothing but
/// the weight (exp(unmatched_log_lik)). Landmarks expected in view but not seen count a miss.
static_assert(4 * kMaxObservations <= 255, "pair indices are uint8_t");

PS_HD_INLINE void fastslam1_update_particle(Particle* p, const ScanContext& sc,
                                            const UpdateParams& u, ParticleUpdateStats* st) {
  constexpr int kMaxPairs = 4 * kMaxObservations;
  const Pose2 pose = p->pose;
  const float c = cosf(pose.theta_rad);
  const float s = sinf(pose.theta_rad);
  const float sr2 = u.sigma_range_m * u.sigma_range_m;
  const float sb2 = u.sigma_bearing_rad * u.sigma_bearing_rad;
  const int32_t n0 = p->n;

  float best_d2[kMaxObservations];
  int32_t assigned[kMaxObservations];
  for (int32_t j = 0; j < sc.count; ++j) {
    best_d2[j] = 3.0e38f;
    assigned[j] = -1;
  }
  uint8_t fresh[kMaxLandmarks];
  for (int32_t k = 0; k < kMaxLandmarks; ++k) fresh[k] = 0;

  // Landmarks in the robot frame, once per landmark (shared by all observations).
  float rx[kMaxLandmarks];
  float ry[kMaxLandmarks];
  float tr_p[kMaxLandmarks];
  for (int32_t k = 0; k < n0; ++k) {
    const float dx = p->lx[k] - pose.x_m;
    const float dy = p->ly[k] - pose.y_m;
    rx[k] = c * dx + s * dy;
    ry[k] = -s * dx + c * dy;
    tr_p[k] = u.new_d2 * (p->pxx[k] + p->pyy[k]);
  }

  // Candidate pairs. A Euclidean pre-test skips the full prediction: the Mahalanobis distance is
  // at least |offset|^2 / trace(S_world) with trace(S_world) = trace(P) + sr2 + r^2 sb2, so a
  // pair failing it cannot be within new_d2. Predictions of the pairs that pass are kept for the
  // update, so nothing is computed twice.
  // Everything the update needs is kept per pair, so no prediction, division or inverse is
  // computed twice.
  struct Pair {
    float d2, nr, nb, det;
    Mat2 h;
    Sym2 s, si;
    uint8_t j, k;
  };
  Pair pair[kMaxPairs];
  uint8_t order[kMaxPairs];
  int32_t pairs = 0;
  for (int32_t j = 0; j < sc.count; ++j) {
    const bool by_id = sc.known_id[j] >= 0;
    const float bound = u.new_d2 * (sr2 + sc.range_m[j] * sc.range_m[j] * sb2);
    const float inv_rj = 1.0f / sc.range_m[j];
    const float ux = sc.cx_m[j] * inv_rj;  // unit vector of the observation, robot frame
    const float uy = sc.cy_m[j] * inv_rj;
    // Branch-free pre-test over all landmarks (the loop vectorises, counting its hits), then
    // the full test on the few survivors; the scan stops at the last hit.
    int32_t hit[kMaxLandmarks];
    int32_t remaining = 0;
    if (by_id) {
      for (int32_t k = 0; k < n0; ++k) {
        hit[k] = p->id[k] == sc.known_id[j] ? 1 : 0;
        remaining += hit[k];
      }
    } else {
      const float ox = sc.cx_m[j];
      const float oy = sc.cy_m[j];
      for (int32_t k = 0; k < n0; ++k) {
        const float ex = rx[k] - ox;
        const float ey = ry[k] - oy;
        hit[k] = (ex * ex + ey * ey) <= bound + tr_p[k] ? 1 : 0;
        remaining += hit[k];
      }
    }
    for (int32_t k = 0; remaining > 0; ++k) {
      if (!hit[k]) continue;
      --remaining;
      const float q = rx[k] * rx[k] + ry[k] * ry[k];
      if (!(q > 1e-12f)) continue;
      const float r = sqrtf(q);
      const float inv_r = 1.0f / r;
      const float inv_q = inv_r * inv_r;
      // H in the world frame (what the EKF needs), from the world offset of the landmark.
      const float dxw = p->lx[k] - pose.x_m;
      const float dyw = p->ly[k] - pose.y_m;
      const Mat2 h{dxw * inv_r, dyw * inv_r, -dyw * inv_q, dxw * inv_q};
      Sym2 sm = congruence(h, Sym2{p->pxx[k], p->pxy[k], p->pyy[k]});
      sm.a += sr2;
      sm.c += sb2;
      Sym2 si;
      if (!inverse(sm, &si)) continue;
      // Bearing innovation = signed angle from the predicted to the observed direction; for
      // the small angles that matter a series replaces atan2 (error < 1e-9 rad below 0.1 rad).
      const float cross = rx[k] * uy - ry[k] * ux;
      const float dot = rx[k] * ux + ry[k] * uy;
      float nb;
      if (dot > 0.0f && fabsf(cross) < 0.1f * dot) {
        const float t = cross / dot;
        const float t2 = t * t;
        nb = t * (1.0f - t2 * (1.0f / 3.0f - t2 * (0.2f - t2 * (1.0f / 7.0f))));
      } else {
        nb = atan2f(cross, dot);
      }
      const float nr = sc.range_m[j] - r;
      const float d2 = quad(si, nr, nb);
      if (d2 < best_d2[j]) best_d2[j] = d2;
      if ((by_id || d2 < u.gate_d2) && pairs < kMaxPairs) {
        // Pairs stay where they are; an index list is kept sorted by d2 (ties keep discovery
        // order: deterministic).
        pair[pairs] =
            Pair{d2, nr, nb, det(sm), h, sm, si, static_cast<uint8_t>(j), static_cast<uint8_t>(k)};
        int32_t at = pairs;
        while (at > 0 && pair[order[at - 1]].d2 > d2) {
          order[at] = order[at - 1];
          --at;
        }
        order[at] = static_cast<uint8_t>(pairs);
        ++pairs;
      }
    }
  }

  // Greedy one-to-one assignment in increasing distance, then the EKF update of each match.
  // The Gaussian normalisers are multiplied (in double: 8 determinants of ~1e-9 underflow a
  // float) so one logarithm serves all matches.
  float log_w = p->log_w;
  float d2_sum = 0.0f;
  double det_prod = 1.0;
  int32_t matches = 0;
  for (int32_t i = 0; i < pairs; ++i) {
    const Pair& pr = pair[order[i]];
    const int32_t j = pr.j;
    const int32_t k = pr.k;
    if (assigned[j] >= 0 || fresh[k]) continue;
    assigned[j] = k;
    fresh[k] = 1;
    d2_sum += pr.d2;
    det_prod *= static_cast<double>(pr.det);
    ++matches;
    Sym2 pk{p->pxx[k], p->pxy[k], p->pyy[k]};
    float mx = p->lx[k];
    float my = p->ly[k];
    ekf_update_with_inverse(&mx, &my, &pk, pr.h, pr.s, pr.si, pr.nr, pr.nb);
    p->lx[k] = mx;
    p->ly[k] = my;
    p->pxx[k] = pk.a;
    p->pxy[k] = pk.b;
    p->pyy[k] = pk.c;
    p->seen[k] += 1;
    p->misses[k] = 0;
    p->last_seen[k] = sc.scan_index;
  }
  if (matches > 0) {
    // sum of gaussian_log_likelihood(d2_i, det_i) over the matches
    log_w += -0.5f * d2_sum - 1.8378770664093453f * static_cast<float>(matches) -
             0.5f * static_cast<float>(log(det_prod));
  }

  // Expected but not seen: count a miss; remove landmarks that keep failing to appear.
  // (Before new landmarks are added: new ones and evicted slots are never "missed".)
  const float max_r = u.max_range_m - u.view_margin_m;
  const float max_r2 = max_r > 0.0f ? max_r * max_r : 0.0f;
  const float min_r2 = u.min_range_m * u.min_range_m;
  const float ch = u.cos_half_fov;
  for (int32_t k = n0 - 1; k >= 0; --k) {
    if (fresh[k]) continue;
    const float r2 = rx[k] * rx[k] + ry[k] * ry[k];
    // rx >= |r| cos(half field), written without a square root.
    const bool in_field = ch >= 0.0f ? (rx[k] >= 0.0f && rx[k] * rx[k] >= r2 * ch * ch)
                                     : (rx[k] >= 0.0f || rx[k] * rx[k] <= r2 * ch * ch);
    if (!(r2 >= min_r2 && r2 <= max_r2 && in_field)) continue;
    p->misses[k] += 1;
    const bool tentative = p->seen[k] < u.confirm_seen;
    if ((tentative && p->misses[k] >= u.tentative_max_misses) ||
        p->misses[k] >= u.confirmed_max_misses) {
      particle_remove_landmark(p, k);
      for (int32_t i = k; i < p->n; ++i) fresh[i] = fresh[i + 1];
    }
  }

  // Observations without a landmark: new landmark, or only a weight penalty.
  for (int32_t j = 0; j < sc.count; ++j) {
    if (assigned[j] >= 0) continue;
    bool create;
    if (sc.known_id[j] >= 0) {
      create = true;
      for (int32_t k = 0; k < p->n; ++k) {
        if (p->id[k] == sc.known_id[j]) create = false;
      }
    } else {
      create = best_d2[j] >= u.new_d2;
    }
    if (!create) {
      log_w += u.unmatched_log_lik;
      continue;
    }
    log_w += u.new_log_lik;
    const int32_t k = particle_new_slot(p, fresh, u, st);
    if (k < 0) continue;
    float lx;
    float ly;
    Mat2 g;
    invert_observation(pose, sc.range_m[j], sc.bearing_rad[j], &lx, &ly, &g);
    const Sym2 pk = congruence(g, Sym2{sr2, 0.0f, sb2});
    particle_set_landmark(p, k, lx, ly, pk.a, pk.b, pk.c, sc.scan_index, sc.known_id[j]);
    fresh[k] = 1;
  }
  p->log_w = log_w;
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
PS_HD_INLINE void thesis_update_particle(Particle* p, const ScanContext& sc, const UpdateParams& u,
                                         ParticleUpdateStats* st) {
  const Pose2 pose = p->pose;
  const float c = cosf(pose.theta_rad);
  const float s = sinf(pose.theta_rad);
  const float gate2 = u.thesis_gate_m * u.thesis_gate_m;
  const float sa = u.thesis_sigma_bearing_rad;
  const float sr = u.thesis_sigma_range_m;
  // log(sigma_a sqrt(2 pi)) + log(sigma_r sqrt(2 pi)): the normalisers of the weight formula.
  const float log_norm = u.thesis_log_norm;
  uint8_t fresh[kMaxLandmarks];
  for (int32_t k = 0; k < kMaxLandmarks; ++k) fresh[k] = 0;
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
      const int32_t k = particle_new_slot(p, fresh, u, st);
      if (k >= 0) {
        particle_set_landmark(p, k, wx, wy, 0.0f, 0.0f, 0.0f, sc.scan_index, sc.known_id[j]);
        fresh[k] = 1;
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
      const float da = acosf(ni) / sa;
      const float dr = (zr - sc.range_m[j]) / sr;
      log_w += -0.5f * (da * da + dr * dr) - log_norm;
    }
    const float cnt = static_cast<float>(p->seen[k]);
    p->lx[k] = (p->lx[k] * cnt + wx) / (cnt + 1.0f);
    p->ly[k] = (p->ly[k] * cnt + wy) / (cnt + 1.0f);
    p->seen[k] += 1;
    p->last_seen[k] = sc.scan_index;
    fresh[k] = 1;
  }
  p->log_w = log_w;

  for (int32_t k = p->n - 1; k >= 0; --k) {
    if (p->seen[k] < u.thesis_prune_min_seen &&
        sc.scan_index - p->last_seen[k] > static_cast<uint32_t>(u.thesis_prune_after)) {
      particle_remove_landmark(p, k);
    }
  }
}

}  // namespace poleslam::estimator
