#include "estimator/particle_filter_cpu.hpp"

#include <cmath>
#include <limits>
#include <new>

#include "estimator/fast_math.hpp"
#include "estimator/particle_steps.hpp"
#include "estimator/resample.hpp"
#include "estimator/step_setup.hpp"
#include "isa/update_kernels.hpp"
#include "weighted_cloud.hpp"

namespace poleslam::estimator {
namespace {

// Inputs larger than this are not wheel increments but garbage (a counter reset, a unit error).
constexpr float kMaxWheelIncrementRad = 1000.0f;
constexpr float kMaxTwistDtS = 10.0f;

}  // namespace

const char* to_string(CpuIsa isa) {
  switch (isa) {
    case CpuIsa::kAuto:
      return "auto";
    case CpuIsa::kBaseline:
      return "baseline";
    case CpuIsa::kAvx2:
      return "avx2";
  }
  return "unknown";
}

bool cpu_isa_available(CpuIsa isa) {
  switch (isa) {
    case CpuIsa::kAuto:
    case CpuIsa::kBaseline:
      return true;
    case CpuIsa::kAvx2:
#if defined(POLESLAM_HAVE_AVX2_KERNELS)
      // Checks the CPU and that the OS saves the AVX registers (GCC and Clang do both). The
      // explicit init makes the answer valid during static initialisation too.
      __builtin_cpu_init();
      return __builtin_cpu_supports("avx2") != 0;
#else
      return false;
#endif
  }
  return false;
}

ParticleFilterCpu::ParticleFilterCpu(CpuIsa isa) : requested_isa_(isa) {}

const Estimate& ParticleFilterCpu::estimate() const {
  if (estimate_dirty_) {
    // Logically const: the estimate is a cache of the particle state. Called from the thread
    // that drives the filter (the Filter threading contract), so no other call runs meanwhile.
    auto* self = const_cast<ParticleFilterCpu*>(this);
    self->compute_estimate();
    self->estimate_dirty_ = false;
  }
  return estimate_;
}
ParticleFilterCpu::~ParticleFilterCpu() = default;

Status ParticleFilterCpu::init(const FilterConfig& config) {
  const char* why = nullptr;
  if (validate(config, &why) != Status::kOk) return Status::kInvalidArgument;
  if (!cpu_isa_available(requested_isa_)) return Status::kInvalidArgument;
  initialized_ = false;
  isa_ = requested_isa_;
  if (isa_ == CpuIsa::kAuto) {
    isa_ = cpu_isa_available(CpuIsa::kAvx2) ? CpuIsa::kAvx2 : CpuIsa::kBaseline;
  }
  update_range_ = isa::update_range_baseline;
  motion_noise_ = isa::motion_noise_baseline;
#if defined(POLESLAM_HAVE_AVX2_KERNELS)
  if (isa_ == CpuIsa::kAvx2) {
    update_range_ = isa::update_range_avx2;
    motion_noise_ = isa::motion_noise_avx2;
  }
#endif
  config_ = config;
  params_ = make_update_params(config);
  noise_.configure(config.fastslam, config.mode);
  odometry_.configure(config.odometry);
  const int32_t m = config.particles;
  block_count_ = weight_block_count(m);
  // Value-initialised: unused landmark slots are zero, so particle bytes are reproducible.
  buf_a_.reset(new (std::nothrow) Particle[m]());
  copy_count_.reset(new (std::nothrow) int32_t[m]);
  copy_src_.reset(new (std::nothrow) int32_t[m]);
  copy_dst_.reset(new (std::nothrow) int32_t[m]);
  ancestors_.reset(new (std::nothrow) int32_t[m]);
  weights_.reset(new (std::nothrow) double[m]);
  fixed_.reset(new (std::nothrow) uint64_t[m]);
  indices_.reset(new (std::nothrow) int32_t[m]);
  pstats_.reset(new (std::nothrow) ParticleUpdateStats[m]);
  blocks_.reset(new (std::nothrow) WeightBlock[block_count_]);
  if (!buf_a_ || !copy_count_ || !copy_src_ || !copy_dst_ || !ancestors_ || !weights_ || !fixed_ ||
      !indices_ || !pstats_ || !blocks_) {
    return Status::kOutOfMemory;
  }
  if (site_.init(config.mode == Mode::kThesis ? 0 : config.site.capacity) != Status::kOk) {
    return Status::kOutOfMemory;
  }
  if (!pool_.init(config.threads)) return Status::kBackendError;
  particles_ = buf_a_.get();
  initialized_ = true;
  return reset(config.initial_pose);
}

Status ParticleFilterCpu::reset(const Pose2& pose) {
  if (!initialized_) return Status::kNotInitialized;
  if (!std::isfinite(pose.x_m) || !std::isfinite(pose.y_m) || !std::isfinite(pose.theta_rad)) {
    return Status::kInvalidArgument;
  }
  step_ = 0;
  scan_index_ = 0;
  stats_ = FilterStats{};
  const int32_t m = config_.particles;
  const double w0 = 1.0 / m;
  Pose2 start = pose;
  start.theta_rad = wrap_angle(pose.theta_rad);
  auto body = [&](int32_t b, int32_t e) {
    for (int32_t i = b; i < e; ++i) {
      const RngKey key{config_.seed, 0, static_cast<uint32_t>(i), RngStream::kInit};
      particle_init(&particles_[i], start, config_.initial_sigma_xy_m,
                    config_.initial_sigma_theta_rad, key);
      weights_[i] = w0;
      ancestors_[i] = i;
    }
  };
  pool_.for_ranges(m, body);
  estimate_ = Estimate{};
  estimate_.best_particle = 0;
  estimate_.neff = m;
  compute_estimate();
  estimate_dirty_ = false;
  publish_map();
  site_.clear();
  noise_.reset();
  motion_cov_.reset();
  odometry_.reset();
  float sn;
  float cs;
  ps_sincos(start.theta_rad, &sn, &cs);
  recall_sensor_ = sensor_pose(start, cs, sn, params_);
  return Status::kOk;
}

template <typename Motion>
Status ParticleFilterCpu::run_motion(uint64_t stamp_us, Motion motion) {
  ++step_;
  if (config_.mode == Mode::kFastSlam2) {
    // FastSLAM 2.0 moves every particle without noise; the motion's covariance waits for the
    // update (the caller has added this input to motion_cov_), where each pose is drawn from it
    // and the scan. A long stretch without an update spreads the particles now instead, so that
    // the linearised prior stays small.
    auto exact = [&](int32_t b, int32_t e) {
      for (int32_t i = b; i < e; ++i) motion(&particles_[i], NormalPair{0.0f, 0.0f});
    };
    pool_.for_ranges(config_.particles, exact);
    if (motion_cov_.prior_too_long()) {
      float q[6];
      motion_cov_.packed(q);
      auto diffuse = [&](int32_t b, int32_t e) {
        for (int32_t i = b; i < e; ++i) {
          const RngKey key{config_.seed, step_, static_cast<uint32_t>(i), RngStream::kMotion};
          particle_diffuse(&particles_[i], q, rng_normals4(key, 0));
        }
      };
      pool_.for_ranges(config_.particles, diffuse);
      motion_cov_.reset();
    }
    stats_.predictions++;
    estimate_.stamp_us = stamp_us;
    estimate_.resampled = false;
    estimate_dirty_ = true;
    return Status::kOk;
  }
  auto body = [&](int32_t b, int32_t e) {
    // Noise for a chunk of particles in one vectorised loop, then the motion per particle: the
    // same draws as particle_predict_* makes one particle at a time.
    constexpr int32_t kChunk = 256;
    float n0[kChunk];
    float n1[kChunk];
    for (int32_t cb = b; cb < e; cb += kChunk) {
      const int32_t ce = e - cb < kChunk ? e : cb + kChunk;
      motion_noise_(config_.seed, step_, cb, ce, n0, n1);
      for (int32_t i = cb; i < ce; ++i) motion(&particles_[i], NormalPair{n0[i - cb], n1[i - cb]});
    }
  };
  pool_.for_ranges(config_.particles, body);
  stats_.predictions++;
  estimate_.stamp_us = stamp_us;
  estimate_.resampled = false;
  estimate_dirty_ = true;  // computed when asked: a predict-only rate need not pay for it
  return Status::kOk;
}

Status ParticleFilterCpu::predict(const WheelInput& in) {
  if (!initialized_) return Status::kNotInitialized;
  if (!std::isfinite(in.left_rad) || !std::isfinite(in.right_rad) ||
      std::fabs(in.left_rad) > kMaxWheelIncrementRad ||
      std::fabs(in.right_rad) > kMaxWheelIncrementRad) {
    stats_.rejected_inputs++;
    return Status::kInvalidArgument;
  }
  float left = 0.0f;
  float right = 0.0f;
  odometry_.correct_wheels(in.left_rad, in.right_rad, config_.geometry, &left, &right);
  const MotionNoise noise = odometry_.with_uncertainty(config_.motion);
  if (config_.mode == Mode::kFastSlam2)
    motion_cov_.add_wheels(left, right, config_.geometry, noise);
  return run_motion(in.stamp_us, [&](Particle* p, const NormalPair& q) {
    particle_apply_wheels(p, left, right, config_.geometry, noise, config_.mode, q);
  });
}

Status ParticleFilterCpu::predict(const TwistInput& in) {
  if (!initialized_) return Status::kNotInitialized;
  if (!std::isfinite(in.v_mps) || !std::isfinite(in.omega_radps) || !std::isfinite(in.dt_s) ||
      in.dt_s <= 0.0f || in.dt_s > kMaxTwistDtS) {
    stats_.rejected_inputs++;
    return Status::kInvalidArgument;
  }
  float v = 0.0f;
  float w = 0.0f;
  odometry_.correct_twist(in.v_mps, in.omega_radps, in.dt_s, &v, &w);
  const MotionNoise noise = odometry_.with_uncertainty(config_.motion);
  if (config_.mode == Mode::kFastSlam2) motion_cov_.add_twist(v, w, in.dt_s, noise);
  return run_motion(in.stamp_us, [&](Particle* p, const NormalPair& q) {
    particle_apply_twist(p, v, w, in.dt_s, noise, config_.mode, q);
  });
}

Status ParticleFilterCpu::update(const Scan& scan) {
  if (!initialized_) return Status::kNotInitialized;
  if (scan.count < 0) {
    stats_.rejected_inputs++;
    return Status::kInvalidArgument;
  }
  ++step_;
  ++scan_index_;
  const int32_t skipped = make_scan_context(scan, config_.sensor, scan_index_, &scan_);
  stats_.rejected_observations += static_cast<uint64_t>(skipped);
  if (scan.count > kMaxObservations) {
    stats_.rejected_observations += static_cast<uint64_t>(scan.count - kMaxObservations);
  }
  // FastSLAM 2.0's motion prior since the last update and the key of its pose draws.
  motion_cov_.packed(scan_.motion_cov);
  scan_.rng_seed = config_.seed;
  scan_.rng_step = step_;
  motion_cov_.reset();
  // Archived poles near the scanner, less those the best particle already carries.
  site_.recall(recall_sensor_, config_.sensor.max_range_m + config_.site.recall_margin_m,
               estimate_.map, estimate_.landmark_count, &scan_.recall);
  const int32_t m = config_.particles;

  // 1. Per-particle association, landmark update and weight, with the adapted noise.
  const UpdateParams u = noise_.scaled(params_);
  auto per_particle = [&](int32_t b, int32_t e) {
    update_range_(config_.mode, particles_, b, e, scan_, u, pstats_.get());
  };
  pool_.for_ranges(m, per_particle);

  // 2. Normalised weights, in block order (weighted_cloud.hpp).
  const NormalisedWeights nw = normalise_weights(particles_, m, cloud(), pool_);
  const int32_t best = nw.best;

  for (int32_t i = 0; i < m; ++i) {
    stats_.map_full_drops += pstats_[i].map_full_drops;
    stats_.map_full_evictions += pstats_[i].map_full_evictions;
    stats_.site_recalls += pstats_[i].recalled;
  }
  estimate_.stamp_us = scan.stamp_us;
  // From the exact fixed-point sums: the same Neff (and resampling decision) on every backend.
  estimate_.neff = nw.neff;
  estimate_.best_particle = best;
  compute_estimate();
  estimate_dirty_ = false;
  publish_map();
  update_site_map();
  noise_.observe(pstats_[best]);
  odometry_.observe(particles_[best].pose);
  estimate_.odometry_distance_scale = static_cast<float>(odometry_.distance_scale());
  estimate_.odometry_turn_scale = static_cast<float>(odometry_.turn_scale());
  estimate_.noise_scale_range = noise_.range_scale();
  estimate_.noise_scale_bearing = noise_.bearing_scale();

  const double ratio = config_.mode == Mode::kThesis
                           ? 0.5
                           : static_cast<double>(config_.fastslam.resample_neff_ratio);
  estimate_.resampled = estimate_.neff < ratio * m;
  if (estimate_.resampled) resample();
  stats_.updates++;
  return Status::kOk;
}

void ParticleFilterCpu::resample() {
  const int32_t m = config_.particles;
  // Copies per particle from the fixed-point weights (resample.hpp: the same draws on every
  // backend).
  const CloudBuffers b = cloud();
  if (config_.mode == Mode::kThesis) {
    // Thesis section 3.5: M independent draws, each searched in the cumulative weights.
    uint64_t* cdf = b.fixed;
    const uint64_t total = fixed_cdf(cdf, m, cdf);
    auto body = [&](int32_t lo, int32_t hi) {
      for (int32_t i = lo; i < hi; ++i) {
        const RngKey key{config_.seed, step_, static_cast<uint32_t>(i), RngStream::kResample};
        const r123::Philox4x32::ctr_type r = rng_block(key, 0);
        const uint64_t d = multinomial_draw(total, r.v[0], r.v[1]);
        indices_[i] = cdf_search([cdf](int32_t s) { return cdf[s]; }, m, d);
      }
    };
    pool_.for_ranges(m, body);
    for (int32_t i = 0; i < m; ++i) b.copy_count[i] = 0;
    for (int32_t i = 0; i < m; ++i) b.copy_count[indices_[i]]++;
  } else {
    systematic_copy_counts(m, config_.seed, step_, b);
  }
  apply_copies(particles_, m, b, ancestors_.get(), pool_, &estimate_.best_particle);
  stats_.resamples++;
}

void ParticleFilterCpu::compute_estimate() {
  weighted_pose(particles_, config_.particles, estimate_.best_particle, cloud(), pool_, &estimate_);
}

CloudBuffers ParticleFilterCpu::cloud() const {
  return CloudBuffers{weights_.get(),    fixed_.get(),    blocks_.get(),  block_count_,
                      copy_count_.get(), copy_src_.get(), copy_dst_.get()};
}

void ParticleFilterCpu::update_site_map() {
  // From the best particle's own pose (not the weighted mean): both backends hold it bit for bit.
  const Pose2 bp = particles_[estimate_.best_particle].pose;
  float sn;
  float cs;
  ps_sincos(bp.theta_rad, &sn, &cs);
  recall_sensor_ = sensor_pose(bp, cs, sn, params_);
  site_.merge(estimate_.map, estimate_.landmark_count, recall_sensor_, params_,
              config_.fastslam.same_pole_m, scan_index_);
}

void ParticleFilterCpu::publish_map() {
  // The most likely particle's map is the reported one.
  estimate_.landmark_count = particle_confirmed_map(particles_[estimate_.best_particle],
                                                    config_.fastslam.confirm_seen, estimate_.map);
}

}  // namespace poleslam::estimator
