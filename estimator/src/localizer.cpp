#include "estimator/localizer.hpp"

#include <cmath>
#include <limits>
#include <new>
#include <utility>

#include "estimator/particle_steps.hpp"
#include "estimator/resample.hpp"
#include "estimator/step_setup.hpp"
#include "weighted_cloud.hpp"

namespace poleslam::estimator {
namespace {

constexpr float kMaxWheelIncrementRad = 1000.0f;
constexpr float kMaxTwistDtS = 10.0f;
// Grid cells per pole of capacity (and a floor): sparse enough to stay small, dense enough that
// a cell holds a few poles on any site up to the capacity.
constexpr int32_t kCellsPerPole = 4;
constexpr int32_t kMinCells = 1024;
// Not converged: resampled particles are spread by this fraction of the observation widening.
constexpr float kJitterFraction = 0.25f;
// "Converged" also needs the best particle to explain at least this fraction of the
// observations with the sharp likelihood, smoothed over scans by this factor (clutter and
// occlusions make single scans noisy).
constexpr float kMinMatchFraction = 0.5f;
constexpr float kMatchSmoothing = 0.2f;

bool finite_pole(const SiteLandmark& l) {
  const bool fin = std::isfinite(l.x_m) && std::isfinite(l.y_m) && std::isfinite(l.cov_xx) &&
                   std::isfinite(l.cov_xy) && std::isfinite(l.cov_yy);
  return fin && l.cov_xx >= 0.0f && l.cov_yy >= 0.0f &&
         l.cov_xy * l.cov_xy <= l.cov_xx * l.cov_yy * 1.0001f;
}

}  // namespace

Localizer::Localizer() = default;
Localizer::Localizer(std::unique_ptr<LocWeigher> weigher) : weigher_(std::move(weigher)) {}
Localizer::~Localizer() = default;

Status Localizer::init(const FilterConfig& config) {
  const char* why = nullptr;
  if (validate(config, &why) != Status::kOk) return Status::kInvalidArgument;
  initialized_ = false;
  config_ = config;
  params_ = make_update_params(config);
  odometry_.configure(config.odometry);
  const int32_t m = config.particles;
  block_count_ = weight_block_count(m);
  capacity_ = config.localisation.map_capacity;
  cell_capacity_ = capacity_ * kCellsPerPole > kMinCells ? capacity_ * kCellsPerPole : kMinCells;
  particles_.reset(new (std::nothrow) LocParticle[m]());
  weights_.reset(new (std::nothrow) double[m]);
  fixed_.reset(new (std::nothrow) uint64_t[m]);
  copy_count_.reset(new (std::nothrow) int32_t[m]);
  copy_src_.reset(new (std::nothrow) int32_t[m]);
  copy_dst_.reset(new (std::nothrow) int32_t[m]);
  matched_.reset(new (std::nothrow) int32_t[m]);
  blocks_.reset(new (std::nothrow) WeightBlock[block_count_]);
  px_.reset(new (std::nothrow) float[capacity_]);
  py_.reset(new (std::nothrow) float[capacity_]);
  pxx_.reset(new (std::nothrow) float[capacity_]);
  pxy_.reset(new (std::nothrow) float[capacity_]);
  pyy_.reset(new (std::nothrow) float[capacity_]);
  pole_cell_.reset(new (std::nothrow) int32_t[capacity_]);
  sorted_.reset(new (std::nothrow) SiteLandmark[capacity_]);
  cell_start_.reset(new (std::nothrow) int32_t[cell_capacity_ + 1]);
  if (!particles_ || !weights_ || !fixed_ || !copy_count_ || !copy_src_ || !copy_dst_ ||
      !matched_ || !blocks_ || !px_ || !py_ || !pxx_ || !pxy_ || !pyy_ || !pole_cell_ || !sorted_ ||
      !cell_start_) {
    return Status::kOutOfMemory;
  }
  if (site_.init(capacity_) != Status::kOk) return Status::kOutOfMemory;
  if (!pool_.init(config.threads)) return Status::kBackendError;
  if (weigher_) {
    log_lik_.reset(new (std::nothrow) float[m]);
    if (!log_lik_) return Status::kOutOfMemory;
    const Status ws = weigher_->init(m, capacity_, cell_capacity_);
    if (ws != Status::kOk) return ws;
  }
  stats_ = FilterStats{};
  lstats_ = LocalizerStats{};
  map_ = loc_map_on(LocMapView{}, px_.get(), py_.get(), pxx_.get(), pxy_.get(), pyy_.get(),
                    cell_start_.get());
  build_grid(0.0f);  // the empty map: one cell, no pole
  weigher_ok_ = !weigher_ || weigher_->set_map(map_) == Status::kOk;
  if (!weigher_ok_) return Status::kBackendError;
  initialized_ = true;
  // Without a map there is no box to spread over: an empty map always tracks.
  return reset(config.initial_pose);
}

void Localizer::build_grid(float max_pole_var) {
  const int32_t n = map_.count;
  float x0 = 0.0f, y0 = 0.0f, x1 = 0.0f, y1 = 0.0f;
  for (int32_t i = 0; i < n; ++i) {
    const SiteLandmark& l = sorted_[i];
    x0 = (i == 0 || l.x_m < x0) ? l.x_m : x0;
    y0 = (i == 0 || l.y_m < y0) ? l.y_m : y0;
    x1 = (i == 0 || l.x_m > x1) ? l.x_m : x1;
    y1 = (i == 0 || l.y_m > y1) ? l.y_m : y1;
  }
  box_[0] = x0;
  box_[1] = y0;
  box_[2] = x1;
  box_[3] = y1;
  // Cells at least as wide as the largest gate radius: the widest observation (at max range,
  // widened as far as annealing goes) plus the most uncertain pole.
  const SensorModel& sm = config_.sensor;
  const float cap = config_.localisation.anneal_max_m;
  const float obs_var =
      sm.sigma_range_m * sm.sigma_range_m +
      sm.max_range_m * sm.max_range_m * sm.sigma_bearing_rad * sm.sigma_bearing_rad +
      2.0f * cap * cap + max_pole_var;
  const float gate_d2 = -2.0f * config_.localisation.outlier_log_likelihood;
  float cell = std::sqrt(gate_d2 * obs_var);
  if (!(cell > 0.01f)) cell = 0.01f;
  const double w = static_cast<double>(x1) - x0;
  const double h = static_cast<double>(y1) - y0;
  // Grow the cells until the grid fits its fixed storage.
  while ((std::floor(w / cell) + 1.0) * (std::floor(h / cell) + 1.0) >
         static_cast<double>(cell_capacity_)) {
    cell *= 1.5f;
  }
  map_.x0_m = x0;
  map_.y0_m = y0;
  map_.inv_cell_m = 1.0f / cell;
  map_.nx = static_cast<int32_t>(std::floor(w / cell)) + 1;
  map_.ny = static_cast<int32_t>(std::floor(h / cell)) + 1;
  const int32_t cells = map_.nx * map_.ny;
  int32_t* start = cell_start_.get();
  for (int32_t c = 0; c <= cells; ++c) start[c] = 0;
  for (int32_t i = 0; i < n; ++i) {
    int32_t ix = static_cast<int32_t>(std::floor((sorted_[i].x_m - x0) * map_.inv_cell_m));
    int32_t iy = static_cast<int32_t>(std::floor((sorted_[i].y_m - y0) * map_.inv_cell_m));
    ix = ix < 0 ? 0 : (ix >= map_.nx ? map_.nx - 1 : ix);
    iy = iy < 0 ? 0 : (iy >= map_.ny ? map_.ny - 1 : iy);
    pole_cell_[i] = iy * map_.nx + ix;
    start[pole_cell_[i] + 1]++;
  }
  for (int32_t c = 0; c < cells; ++c) start[c + 1] += start[c];
  // Counting sort, stable (input order within a cell): the layout depends on the map alone.
  // start[c] is used as the cursor of cell c, then restored.
  for (int32_t i = 0; i < n; ++i) {
    const int32_t k = start[pole_cell_[i]]++;
    px_[k] = sorted_[i].x_m;
    py_[k] = sorted_[i].y_m;
    pxx_[k] = sorted_[i].cov_xx;
    pxy_[k] = sorted_[i].cov_xy;
    pyy_[k] = sorted_[i].cov_yy;
  }
  for (int32_t c = cells; c > 0; --c) start[c] = start[c - 1];
  start[0] = 0;
}

Status Localizer::set_map(const SiteLandmark* poles, int32_t count) {
  if (!initialized_) return Status::kNotInitialized;
  if (count < 0 || count > capacity_) {
    lstats_.rejected_maps++;
    return Status::kCapacity;
  }
  if (count > 0 && poles == nullptr) {
    lstats_.rejected_maps++;
    return Status::kInvalidArgument;
  }
  float max_var = 0.0f;
  for (int32_t i = 0; i < count; ++i) {
    if (!finite_pole(poles[i])) {
      lstats_.rejected_maps++;
      return Status::kInvalidArgument;
    }
    max_var = poles[i].cov_xx > max_var ? poles[i].cov_xx : max_var;
    max_var = poles[i].cov_yy > max_var ? poles[i].cov_yy : max_var;
  }
  for (int32_t i = 0; i < count; ++i) sorted_[i] = poles[i];
  map_.count = count;
  build_grid(max_var);
  (void)site_.assign(poles, count);  // count <= capacity: always kOk
  if (weigher_) {
    weigher_ok_ = weigher_->set_map(map_) == Status::kOk;
    if (!weigher_ok_) return Status::kBackendError;
  }
  if (config_.localisation.global_start && count > 0) return reset_global();
  return reset(config_.initial_pose);
}

void Localizer::restart_common(bool global) {
  step_ = 0;
  scan_index_ = 0;
  const int32_t m = config_.particles;
  const double w0 = 1.0 / m;
  for (int32_t i = 0; i < m; ++i) weights_[i] = w0;
  estimate_ = Estimate{};
  estimate_.neff = m;
  estimate_dirty_ = false;
  compute_estimate();
  odometry_.reset();
  state_ = LocalizerState{};
  state_.global = global;
  state_.match_fraction = global ? 0.0f : 1.0f;
  state_.map_poles = map_.count;
  lstats_.restarts++;
  note_convergence(0);
}

Status Localizer::reset(const Pose2& pose) {
  if (!initialized_) return Status::kNotInitialized;
  if (!std::isfinite(pose.x_m) || !std::isfinite(pose.y_m) || !std::isfinite(pose.theta_rad)) {
    return Status::kInvalidArgument;
  }
  Pose2 start = pose;
  start.theta_rad = wrap_angle(pose.theta_rad);
  const uint64_t restart = lstats_.restarts;
  auto body = [&](int32_t b, int32_t e) {
    for (int32_t i = b; i < e; ++i) {
      // The SLAM filters' initial draws at the first start; a restart draws afresh.
      const RngKey key{config_.seed, restart << 40, static_cast<uint32_t>(i), RngStream::kInit};
      loc_init_around(&particles_[i], start, config_.initial_sigma_xy_m,
                      config_.initial_sigma_theta_rad, key);
    }
  };
  pool_.for_ranges(config_.particles, body);
  restart_common(false);
  return Status::kOk;
}

void Localizer::relocalise() {
  // As reset_global, but the step counter runs on (no draw repeats) and the run's start and
  // relocalisation count are kept: the time to converge counts from the first start.
  const uint64_t start = state_.start_stamp_us;
  const int32_t count = state_.relocalisations + 1;
  const uint64_t step = step_;
  (void)reset_global();
  step_ = step;
  state_.start_stamp_us = start;
  state_.relocalisations = count;
  lstats_.relocalisations++;
}

Status Localizer::reset_global() {
  if (!initialized_) return Status::kNotInitialized;
  if (map_.count == 0) return Status::kInvalidArgument;
  const float g = config_.localisation.global_margin_m;
  const float x0 = box_[0] - g, y0 = box_[1] - g, x1 = box_[2] + g, y1 = box_[3] + g;
  const uint64_t restart = lstats_.restarts;
  auto body = [&](int32_t b, int32_t e) {
    for (int32_t i = b; i < e; ++i) {
      const RngKey key{config_.seed, restart << 40, static_cast<uint32_t>(i), RngStream::kInit};
      loc_init_uniform(&particles_[i], x0, y0, x1, y1, key);
    }
  };
  pool_.for_ranges(config_.particles, body);
  restart_common(true);
  return Status::kOk;
}

template <typename Motion>
Status Localizer::run_motion(uint64_t stamp_us, Motion motion) {
  ++step_;
  if (state_.start_stamp_us == 0) state_.start_stamp_us = stamp_us;
  auto body = [&](int32_t b, int32_t e) {
    for (int32_t i = b; i < e; ++i) {
      const RngKey key{config_.seed, step_, static_cast<uint32_t>(i), RngStream::kMotion};
      motion(&particles_[i], particle_motion_noise(key));
    }
  };
  pool_.for_ranges(config_.particles, body);
  stats_.predictions++;
  estimate_.stamp_us = stamp_us;
  estimate_.resampled = false;
  estimate_dirty_ = true;
  return Status::kOk;
}

Status Localizer::predict(const WheelInput& in) {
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
  return run_motion(in.stamp_us, [&](LocParticle* p, const NormalPair& q) {
    loc_apply_wheels(p, left, right, config_.geometry, noise, q);
  });
}

Status Localizer::predict(const TwistInput& in) {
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
  return run_motion(in.stamp_us, [&](LocParticle* p, const NormalPair& q) {
    loc_apply_twist(p, v, w, in.dt_s, noise, q);
  });
}

Status Localizer::update(const Scan& scan) {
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
  loc_scan_from_context(scan_, config_.sensor.sigma_range_m, config_.sensor.sigma_range_rel,
                        config_.sensor.sigma_bearing_rad, &loc_scan_);
  if (state_.start_stamp_us == 0) state_.start_stamp_us = scan.stamp_us;
  const int32_t m = config_.particles;
  const Estimate& prior = estimate();  // the cloud before this scan (annealing)

  // 1. Weights. While not converged, observations are widened by the cloud's spread, at least
  // the convergence thresholds (a collapsed cloud in the wrong place still sees the poles near
  // it) and at most anneal_max_m.
  const LocWeighParams sharp = weigh_params(0.0f, 0.0f);
  LocWeighParams wp = sharp;
  float jitter_xy = 0.0f;
  float jitter_th = 0.0f;
  if (!state_.converged && config_.localisation.anneal_max_m > 0.0f) {
    const LocalisationParams& lp = config_.localisation;
    const float cap = lp.anneal_max_m;
    const float cap_th = cap / config_.sensor.max_range_m;
    const float sxy = static_cast<float>(std::sqrt(0.5 * (prior.cov[0][0] + prior.cov[1][1])));
    const float sth = static_cast<float>(std::sqrt(prior.cov[2][2]));
    const float exy = std::fmin(std::fmax(sxy, lp.converged_sigma_xy_m), cap);
    const float eth = std::fmin(std::fmax(sth, lp.converged_sigma_theta_rad), cap_th);
    wp = weigh_params(exy * exy, eth * eth);
    // Resampled copies are spread by a fraction of the widening, so the cloud can move to
    // where the coarse likelihood points.
    jitter_xy = kJitterFraction * exy;
    jitter_th = kJitterFraction * eth;
  }
  if (weigher_) {
    // The same function on the device; nothing of the cloud changes before it answers.
    if (!weigher_ok_ || weigher_->weigh(particles_.get(), m, loc_scan_, params_, wp,
                                        log_lik_.get(), matched_.get()) != Status::kOk) {
      stats_.rejected_inputs++;
      return Status::kBackendError;
    }
    const float* ll = log_lik_.get();
    auto add = [&](int32_t b, int32_t e) {
      for (int32_t i = b; i < e; ++i) particles_[i].log_w += ll[i];
    };
    pool_.for_ranges(m, add);
  } else {
    auto weigh = [&](int32_t b, int32_t e) {
      for (int32_t i = b; i < e; ++i) {
        particles_[i].log_w += loc_scan_log_likelihood(particles_[i].pose, loc_scan_, map_,
                                                       params_, wp, &matched_[i]);
      }
    };
    pool_.for_ranges(m, weigh);
  }

  // 2. Normalised weights, in block order (weighted_cloud.hpp).
  const NormalisedWeights nw = normalise_weights(particles_.get(), m, cloud(), pool_);
  const int32_t best = nw.best;

  estimate_.stamp_us = scan.stamp_us;
  estimate_.neff = nw.neff;
  estimate_.best_particle = best;
  compute_estimate();
  estimate_dirty_ = false;
  // How well the best pose explains the scan with the sharp likelihood: part of "converged", so
  // that a tight cloud in the wrong place (every observation an outlier) is not converged.
  int32_t sharp_matched = matched_[best];
  if (wp.extra_var_m2 > 0.0f || wp.extra_theta_var > 0.0f) {
    (void)loc_scan_log_likelihood(particles_[best].pose, loc_scan_, map_, params_, sharp,
                                  &sharp_matched);
  }
  if (loc_scan_.count > 0) {
    const float frac = static_cast<float>(sharp_matched) / static_cast<float>(loc_scan_.count);
    state_.match_fraction += kMatchSmoothing * (frac - state_.match_fraction);
  }
  state_.observations_last = loc_scan_.count;
  state_.matched_last = sharp_matched;
  lstats_.observations += static_cast<uint64_t>(loc_scan_.count);
  lstats_.matched_observations += static_cast<uint64_t>(matched_[best]);
  lstats_.outlier_observations += static_cast<uint64_t>(loc_scan_.count - matched_[best]);
  note_convergence(scan.stamp_us);
  // The odometry calibration compares the estimate with the raw odometry: only a converged
  // estimate is a reference. A window opened during a global search (the best particle jumps
  // metres between scans) taught scale errors of up to 5 % that the fit kept for dozens of
  // windows, and the filter then drifted 5-15 cm between poles (docs/localisation.md).
  if (state_.converged) {
    odometry_.observe(particles_[best].pose);
  } else {
    odometry_.discard_window();
  }
  estimate_.odometry_distance_scale = static_cast<float>(odometry_.distance_scale());
  estimate_.odometry_turn_scale = static_cast<float>(odometry_.turn_scale());

  estimate_.resampled =
      estimate_.neff < static_cast<double>(config_.fastslam.resample_neff_ratio) * m;
  if (estimate_.resampled) {
    resample();
    if (jitter_xy > 0.0f) roughen(jitter_xy, jitter_th);
  }
  stats_.updates++;
  // A globally started cloud that converged and then stopped explaining the scans (the
  // half-turn twin of a near-symmetric site, a wrong place): localise globally again.
  const bool lost =
      state_.ever_converged && !state_.converged && state_.match_fraction < kMinMatchFraction;
  state_.lost_scans = lost ? state_.lost_scans + 1 : 0;
  const int32_t after = config_.localisation.relocalise_after_scans;
  if (state_.global && after > 0 && state_.lost_scans >= after) relocalise();
  return Status::kOk;
}

void Localizer::note_convergence(uint64_t stamp_us) {
  const double sxy = config_.localisation.converged_sigma_xy_m;
  const double sth = config_.localisation.converged_sigma_theta_rad;
  const Estimate& e = estimate_;
  state_.converged = e.cov[0][0] < sxy * sxy && e.cov[1][1] < sxy * sxy &&
                     e.cov[2][2] < sth * sth && state_.match_fraction >= kMinMatchFraction;
  if (stamp_us == 0) return;  // a restart: no update yet
  state_.updates_to_converge += state_.ever_converged ? 0 : 1;
  if (state_.converged && !state_.ever_converged) {
    state_.ever_converged = true;
    state_.converged_stamp_us = stamp_us;
  }
}

LocWeighParams Localizer::weigh_params(float extra_var_m2, float extra_theta_var) const {
  LocWeighParams w{};
  w.outlier_ll = config_.localisation.outlier_log_likelihood;
  w.gate_d2 = -2.0f * w.outlier_ll;
  w.extra_var_m2 = extra_var_m2;
  w.extra_theta_var = extra_theta_var;
  return w;
}

void Localizer::roughen(float sigma_xy, float sigma_th) {
  // Keyed by the update's step on the motion stream, block 1: no motion step uses that step
  // number, so these draws never coincide with a motion draw.
  auto body = [&](int32_t b, int32_t e) {
    for (int32_t i = b; i < e; ++i) {
      const RngKey key{config_.seed, step_, static_cast<uint32_t>(i), RngStream::kMotion};
      const NormalQuad q = rng_normals4(key, 1);
      Pose2& p = particles_[i].pose;
      p.x_m += sigma_xy * q.n[0];
      p.y_m += sigma_xy * q.n[1];
      p.theta_rad = wrap_angle(p.theta_rad + sigma_th * q.n[2]);
    }
  };
  pool_.for_ranges(config_.particles, body);
}

void Localizer::resample() {
  const int32_t m = config_.particles;
  const CloudBuffers b = cloud();
  systematic_copy_counts(m, config_.seed, step_, b);
  apply_copies(particles_.get(), m, b, nullptr, pool_, &estimate_.best_particle);
  stats_.resamples++;
}

const Estimate& Localizer::estimate() const {
  if (estimate_dirty_) {
    // Logically const: a cache of the particle state, computed on the driving thread.
    auto* self = const_cast<Localizer*>(this);
    self->compute_estimate();
    self->estimate_dirty_ = false;
  }
  return estimate_;
}

void Localizer::compute_estimate() {
  weighted_pose(particles_.get(), config_.particles, estimate_.best_particle, cloud(), pool_,
                &estimate_);
  estimate_.landmark_count = 0;  // the map is the shared one (site_map())
}

CloudBuffers Localizer::cloud() const {
  return CloudBuffers{weights_.get(),    fixed_.get(),    blocks_.get(),  block_count_,
                      copy_count_.get(), copy_src_.get(), copy_dst_.get()};
}

}  // namespace poleslam::estimator
