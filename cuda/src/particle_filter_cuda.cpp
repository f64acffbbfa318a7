// cuda/src/particle_filter_cuda.cpp: host side of the CUDA backend (plain C++ over the CUDA
// runtime API; the kernels are in filter_kernels.cu).
#include "cuda_backend/particle_filter_cuda.hpp"

#include <cuda_runtime_api.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>

#include "cuda_check.hpp"
#include "estimator/angle.hpp"
#include "estimator/fast_math.hpp"
#include "estimator/rng.hpp"
#include "estimator/step_setup.hpp"
#include "filter_kernels.hpp"

// Every CUDA call goes through PS_CUDA_CHECK: on failure the filter records the call, the CUDA
// error, file and line (last_error()), becomes failed, and the calling function returns
// kBackendError.

namespace poleslam::cuda_backend {

using estimator::Status;

namespace {

// Same input limits as the CPU backend (particle_filter_cpu.cpp).
constexpr float kMaxWheelIncrementRad = 1000.0f;
constexpr float kMaxTwistDtS = 10.0f;

}  // namespace

struct ParticleFilterCuda::Device {
  cudaStream_t stream = nullptr;
  DeviceBuffers b{};
  StepStatic st{};
  StepIn* host_in = nullptr;    // pinned: the one host-to-device copy of a step reads here
  StepOut* host_out = nullptr;  // pinned: the one device-to-host copy of a step lands here
  // One graph per kind of step, captured at init() and replayed: motions only, update only,
  // motions + update.
  cudaGraphExec_t graph[3] = {nullptr, nullptr, nullptr};
  bool graph_timed = false;  // captured with the stage events
  // Stage timing: start, after the motions, the update kernel, the weights, resampling.
  cudaEvent_t ev[5] = {};
  estimator::Particle* records = nullptr;  // download_particles' record copy (first download)
};

namespace {

enum GraphKind : int { kGraphPredict = 0, kGraphUpdate = 1, kGraphPredictUpdate = 2 };

}  // namespace

bool cuda_device_available(std::string* why) {
  int count = 0;
  cudaError_t err = cudaGetDeviceCount(&count);
  if (err != cudaSuccess) {
    if (why) *why = std::string("cudaGetDeviceCount: ") + cudaGetErrorString(err);
    cudaGetLastError();
    return false;
  }
  if (count <= 0) {
    if (why) *why = "no CUDA device";
    return false;
  }
  err = cudaFree(nullptr);  // creates the context: catches a driver/runtime mismatch here
  if (err != cudaSuccess) {
    if (why) *why = std::string("context creation: ") + cudaGetErrorString(err);
    cudaGetLastError();
    return false;
  }
  return true;
}

ParticleFilterCuda::ParticleFilterCuda() = default;

ParticleFilterCuda::~ParticleFilterCuda() {
  release();
}

Status ParticleFilterCuda::fail(int code, const char* call, const char* file, int line) const {
  format_cuda_error(last_error_, sizeof(last_error_), code, call, file, line);
  failed_ = true;
  return Status::kBackendError;
}

void ParticleFilterCuda::release() {
  initialized_ = false;
  pending_motions_ = 0;
  if (dev_ == nullptr) return;
  // Teardown: errors are ignored (nothing useful to do with them in a destructor).
  DeviceBuffers& b = dev_->b;
  if (dev_->stream) cudaStreamSynchronize(dev_->stream);
  for (cudaGraphExec_t& g : dev_->graph) {
    if (g) cudaGraphExecDestroy(g);
    g = nullptr;
  }
  void* ptrs[] = {b.words[0], b.words[1], b.e,        b.cdf_loc, b.cdf_off,    b.count,
                  b.plan_loc, b.plan_off, b.ancestor, b.moments, b.fixed,      b.maxp,
                  b.state,    b.out,      b.in,       b.pstats,  dev_->records};
  for (void* p : ptrs) {
    if (p) cudaFree(p);
  }
  if (dev_->host_in) cudaFreeHost(dev_->host_in);
  if (dev_->host_out) cudaFreeHost(dev_->host_out);
  for (cudaEvent_t e : dev_->ev) {
    if (e) cudaEventDestroy(e);
  }
  if (dev_->stream) cudaStreamDestroy(dev_->stream);
  cudaGetLastError();
  delete dev_;
  dev_ = nullptr;
}

Status ParticleFilterCuda::init(const estimator::FilterConfig& config) {
  const char* why = nullptr;
  if (estimator::validate(config, &why) != Status::kOk) return Status::kInvalidArgument;
  release();
  failed_ = false;
  last_error_[0] = '\0';
  have_stages_ = false;
  config_ = config;
  dev_ = new (std::nothrow) Device();
  if (dev_ == nullptr) return Status::kOutOfMemory;
  std::string reason;
  if (!cuda_device_available(&reason)) {
    std::snprintf(last_error_, sizeof(last_error_), "no usable CUDA device: %s", reason.c_str());
    failed_ = true;
    return Status::kBackendError;
  }
  DeviceBuffers& b = dev_->b;
  const int32_t m = config.particles;
  b.m = m;
  const size_t blocks = static_cast<size_t>((m + kThreads - 1) / kThreads);
  const size_t update_blocks = static_cast<size_t>((m + kMinUpdateThreads - 1) / kMinUpdateThreads);
  b.pitch = (static_cast<int64_t>(m) + 31) / 32 * 32;
  // Update-kernel variant (docs/cuda_backend.md), for measuring them on one build:
  // POLESLAM_CUDA_UPDATE=staged (default, 64 threads per block) | staged32 | staged128 | local
  // (256 threads per block) | local128 | local64 | local32. (With whole Particles staged, 128 a
  // block were 3-5 % faster at 65,536 and 1M; with SplitParticles, 8 % slower at 65,536 and 1.5 %
  // faster at 1M: docs/performance.md.)
  const char* variant = std::getenv("POLESLAM_CUDA_UPDATE");
  b.update_threads = 0;
  b.staged_threads = kStagedThreads;
  if (variant != nullptr && std::strncmp(variant, "local", 5) == 0) {
    const int t = std::atoi(variant + 5);
    b.update_threads = t == kMinUpdateThreads || t == 64 || t == 128 ? t : kThreads;
  } else if (variant != nullptr && std::strncmp(variant, "staged", 6) == 0) {
    const int t = std::atoi(variant + 6);
    b.staged_threads = t == kMinUpdateThreads || t == kMaxStagedThreads ? t : kStagedThreads;
  }
  // Resampling (filter_kernels.hpp, DeviceBuffers): POLESLAM_CUDA_RESAMPLE=gather (default) |
  // copy (in place, one store; the same particles, for measuring the two on one build).
  const char* resample = std::getenv("POLESLAM_CUDA_RESAMPLE");
  b.gather_resample = resample != nullptr && std::strcmp(resample, "copy") == 0 ? 0 : 1;
  // The fastslam updates' pair table: POLESLAM_CUDA_PAIRS=lean (default) | batch (PairTable, as
  // the CPU; the same particles, for measuring the two on one build).
  const char* pairs = std::getenv("POLESLAM_CUDA_PAIRS");
  b.lean_pairs = pairs != nullptr && std::strcmp(pairs, "batch") == 0 ? 0 : 1;
  // What the staged fastslam updates keep in shared memory: POLESLAM_CUDA_STAGE=split (default:
  // estimator::SplitParticle) | full (the whole Particle) | means (estimator::MeansParticle).
  const char* stage = std::getenv("POLESLAM_CUDA_STAGE");
  b.stage_record = 1;
  if (stage != nullptr && std::strcmp(stage, "full") == 0) b.stage_record = 0;
  if (stage != nullptr && std::strcmp(stage, "means") == 0) b.stage_record = 2;
  StepStatic& st = dev_->st;
  st.mode = config.mode;
  st.geometry = config.geometry;
  st.params = estimator::make_update_params(config);
  noise_.configure(config.fastslam, config.mode);
  odometry_.configure(config.odometry);
  if (site_.init(config.mode == estimator::Mode::kThesis ? 0 : config.site.capacity) !=
      Status::kOk) {
    return Status::kOutOfMemory;
  }
  st.resample_ratio = config.mode == estimator::Mode::kThesis
                          ? 0.5
                          : static_cast<double>(config.fastslam.resample_neff_ratio);
  st.confirm_seen = config.fastslam.confirm_seen;
  st.seed = config.seed;
  // POLESLAM_CUDA_CARVEOUT=0..100: the update kernels' shared-memory carveout in percent (unset:
  // the driver's choice), for measuring the L1 / shared-memory split on one build.
  const char* carveout = std::getenv("POLESLAM_CUDA_CARVEOUT");
  int32_t carveout_percent = -1;
  if (carveout != nullptr && *carveout != '\0') {
    char* end = nullptr;
    const long v = std::strtol(carveout, &end, 10);
    if (*end == '\0' && v >= 0 && v <= 100) carveout_percent = static_cast<int32_t>(v);
  }
  PS_CUDA_CHECK(prepare_kernels(carveout_percent));
  PS_CUDA_CHECK(cudaStreamCreateWithFlags(&dev_->stream, cudaStreamNonBlocking));
  for (cudaEvent_t& e : dev_->ev) PS_CUDA_CHECK(cudaEventCreate(&e));

  // Allocation failures are kOutOfMemory (not sticky: the error is cleared).
  struct Alloc {
    void** ptr;
    size_t bytes;
    bool pinned;
  };
  const size_t store_bytes = sizeof(uint32_t) * kParticleWords * size_t(b.pitch);
  const Alloc allocs[] = {
      {reinterpret_cast<void**>(&b.words[0]), store_bytes, false},
      // The second store only for gather resampling (copy mode never reads or writes it).
      {reinterpret_cast<void**>(&b.words[1]), b.gather_resample ? store_bytes : 0, false},
      {reinterpret_cast<void**>(&b.e), sizeof(double) * m, false},
      {reinterpret_cast<void**>(&b.cdf_loc), sizeof(uint64_t) * m, false},
      {reinterpret_cast<void**>(&b.cdf_off), sizeof(uint64_t) * blocks, false},
      {reinterpret_cast<void**>(&b.count), sizeof(int32_t) * m, false},
      {reinterpret_cast<void**>(&b.plan_loc), sizeof(uint64_t) * m, false},
      {reinterpret_cast<void**>(&b.plan_off), sizeof(uint64_t) * blocks, false},
      {reinterpret_cast<void**>(&b.ancestor), sizeof(int32_t) * m, false},
      {reinterpret_cast<void**>(&b.fixed), sizeof(FixedPartial) * blocks, false},
      {reinterpret_cast<void**>(&b.moments), sizeof(Moments) * blocks, false},
      {reinterpret_cast<void**>(&b.maxp), sizeof(MaxPartial) * update_blocks, false},
      {reinterpret_cast<void**>(&b.pstats), sizeof(estimator::ParticleUpdateStats) * m, false},
      {reinterpret_cast<void**>(&b.state), sizeof(DevState), false},
      {reinterpret_cast<void**>(&b.out), sizeof(StepOut), false},
      {reinterpret_cast<void**>(&b.in), sizeof(StepIn), false},
      {reinterpret_cast<void**>(&dev_->host_in), sizeof(StepIn), true},
      {reinterpret_cast<void**>(&dev_->host_out), sizeof(StepOut), true},
  };
  for (const Alloc& a : allocs) {
    if (a.bytes == 0) continue;
    const cudaError_t err = a.pinned ? cudaMallocHost(a.ptr, a.bytes) : cudaMalloc(a.ptr, a.bytes);
    if (err == cudaErrorMemoryAllocation) {
      cudaGetLastError();
      std::snprintf(last_error_, sizeof(last_error_), "%s of %zu bytes: out of memory",
                    a.pinned ? "cudaMallocHost" : "cudaMalloc", a.bytes);
      release();
      return Status::kOutOfMemory;
    }
    PS_CUDA_CHECK(err);
  }
  *dev_->host_in = StepIn{};
  // Zeroed like the CPU backend's value-initialised buffers: unused landmark slots are 0, so
  // particle bytes are reproducible; the tickets start at 0; the copy counts are 0 between
  // resamplings (k_fill restores it).
  for (uint32_t* w : b.words) {
    if (w != nullptr) PS_CUDA_CHECK(cudaMemsetAsync(w, 0, store_bytes, dev_->stream));
  }
  PS_CUDA_CHECK(cudaMemsetAsync(b.count, 0, sizeof(int32_t) * m, dev_->stream));
  PS_CUDA_CHECK(cudaMemsetAsync(b.state, 0, sizeof(DevState), dev_->stream));
  PS_CUDA_CHECK(cudaMemsetAsync(b.out, 0, sizeof(StepOut), dev_->stream));
  PS_CUDA_CHECK(cudaMemsetAsync(b.in, 0, sizeof(StepIn), dev_->stream));
  const Status g = build_graphs();
  if (g != Status::kOk) return g;
  initialized_ = true;
  return reset(config.initial_pose);
}

Status ParticleFilterCuda::build_graphs() {
  // Each kind of step captured once: the kernels, their fixed arguments (device pointers,
  // constants) and the two copies through the pinned buffers; a step then only writes its
  // inputs into host_in and replays its graph.
  for (int kind = 0; kind < 3; ++kind) {
    if (dev_->graph[kind]) PS_CUDA_CHECK(cudaGraphExecDestroy(dev_->graph[kind]));
    dev_->graph[kind] = nullptr;
    const bool predict = kind != kGraphUpdate;
    const bool update = kind != kGraphPredict;
    const cudaEvent_t* marks = stage_timing_ && update ? dev_->ev : nullptr;
    PS_CUDA_CHECK(cudaStreamBeginCapture(dev_->stream, cudaStreamCaptureModeThreadLocal));
    const cudaError_t err = enqueue_step(dev_->b, dev_->st, predict, update, dev_->host_in,
                                         dev_->host_out, dev_->stream, marks);
    cudaGraph_t graph = nullptr;
    const cudaError_t end = cudaStreamEndCapture(dev_->stream, &graph);
    PS_CUDA_CHECK(err);
    PS_CUDA_CHECK(end);
    const cudaError_t inst = cudaGraphInstantiate(&dev_->graph[kind], graph, 0);
    cudaGraphDestroy(graph);
    PS_CUDA_CHECK(inst);
    PS_CUDA_CHECK(cudaGraphUpload(dev_->graph[kind], dev_->stream));
  }
  dev_->graph_timed = stage_timing_;
  return Status::kOk;
}

Status ParticleFilterCuda::run_graph(int kind) {
  if (dev_->graph_timed != stage_timing_) {
    const Status g = build_graphs();
    if (g != Status::kOk) return g;
  }
  PS_CUDA_CHECK(cudaGraphLaunch(dev_->graph[kind], dev_->stream));
  PS_CUDA_CHECK(cudaStreamSynchronize(dev_->stream));  // the step's one synchronisation
  return Status::kOk;
}

void ParticleFilterCuda::read_pose() const {
  const StepOut& o = *dev_->host_out;
  estimate_.pose = o.pose;
  estimate_.cov[0][0] = o.cov[0];
  estimate_.cov[0][1] = estimate_.cov[1][0] = o.cov[1];
  estimate_.cov[0][2] = estimate_.cov[2][0] = o.cov[2];
  estimate_.cov[1][1] = o.cov[3];
  estimate_.cov[1][2] = estimate_.cov[2][1] = o.cov[4];
  estimate_.cov[2][2] = o.cov[5];
}

Status ParticleFilterCuda::flush_motions() const {
  if (pending_motions_ == 0) return Status::kOk;
  // Logically const (as estimate()): the pending motions are applied and their estimate read.
  auto* self = const_cast<ParticleFilterCuda*>(this);
  dev_->host_in->n_motion = pending_motions_;
  const Status s = self->run_graph(kGraphPredict);
  if (s != Status::kOk) return s;
  self->pending_motions_ = 0;
  // A motion step: pose and covariance only (the CPU backend's compute_estimate()).
  read_pose();
  estimate_.stamp_us = pending_stamp_us_;
  estimate_.resampled = false;
  return Status::kOk;
}

Status ParticleFilterCuda::reset(const estimator::Pose2& pose) {
  if (!initialized_) return Status::kNotInitialized;
  if (failed_) return Status::kBackendError;
  if (!std::isfinite(pose.x_m) || !std::isfinite(pose.y_m) || !std::isfinite(pose.theta_rad)) {
    return Status::kInvalidArgument;
  }
  step_ = 0;
  scan_index_ = 0;
  pending_motions_ = 0;  // motions before a reset have no effect (as on the CPU backend)
  stats_ = estimator::FilterStats{};
  estimator::Pose2 start = pose;
  start.theta_rad = estimator::wrap_angle(pose.theta_rad);
  PS_CUDA_CHECK(enqueue_init(dev_->b, start, config_.initial_sigma_xy_m,
                             config_.initial_sigma_theta_rad, config_.seed, dev_->host_out,
                             dev_->stream));
  PS_CUDA_CHECK(cudaStreamSynchronize(dev_->stream));
  estimate_ = estimator::Estimate{};
  read_pose();
  estimate_.neff = config_.particles;
  site_.clear();
  noise_.reset();
  odometry_.reset();
  motion_cov_.reset();
  float sn;
  float cs;
  estimator::ps_sincos(start.theta_rad, &sn, &cs);
  recall_sensor_ = estimator::sensor_pose(start, cs, sn, dev_->st.params);
  return Status::kOk;
}

Status ParticleFilterCuda::add_motion(uint64_t stamp_us, int32_t twist, float a, float b, float c,
                                      const estimator::MotionNoise& noise) {
  if (pending_motions_ == kMaxPendingMotions) {
    const Status s = flush_motions();
    if (s != Status::kOk) return s;
  }
  // The graph that applies it has not run yet and none is in flight (every replay waits), so
  // the pinned buffer can be written.
  ++step_;
  MotionIn& mi = dev_->host_in->motion[pending_motions_++];
  mi = MotionIn{};
  mi.twist = twist;
  mi.a = a;
  mi.b = b;
  mi.c = c;
  mi.step = step_;
  mi.noise = noise;
  // FastSLAM 2.0 (the caller has added this input to motion_cov_): a long stretch without an
  // update spreads the particles now (the CPU backend's run_motion).
  if (config_.mode == estimator::Mode::kFastSlam2 && motion_cov_.prior_too_long()) {
    mi.diffuse = 1;
    motion_cov_.packed(mi.q);
    motion_cov_.reset();
  }
  pending_stamp_us_ = stamp_us;
  stats_.predictions++;
  return Status::kOk;
}

Status ParticleFilterCuda::predict(const estimator::WheelInput& in) {
  if (!initialized_) return Status::kNotInitialized;
  if (failed_) return Status::kBackendError;
  if (!std::isfinite(in.left_rad) || !std::isfinite(in.right_rad) ||
      std::fabs(in.left_rad) > kMaxWheelIncrementRad ||
      std::fabs(in.right_rad) > kMaxWheelIncrementRad) {
    stats_.rejected_inputs++;
    return Status::kInvalidArgument;
  }
  float left = 0.0f;
  float right = 0.0f;
  odometry_.correct_wheels(in.left_rad, in.right_rad, config_.geometry, &left, &right);
  const estimator::MotionNoise noise = odometry_.with_uncertainty(config_.motion);
  if (config_.mode == estimator::Mode::kFastSlam2) {
    motion_cov_.add_wheels(left, right, config_.geometry, noise);
  }
  return add_motion(in.stamp_us, 0, left, right, 0.0f, noise);
}

Status ParticleFilterCuda::predict(const estimator::TwistInput& in) {
  if (!initialized_) return Status::kNotInitialized;
  if (failed_) return Status::kBackendError;
  if (!std::isfinite(in.v_mps) || !std::isfinite(in.omega_radps) || !std::isfinite(in.dt_s) ||
      in.dt_s <= 0.0f || in.dt_s > kMaxTwistDtS) {
    stats_.rejected_inputs++;
    return Status::kInvalidArgument;
  }
  float v = 0.0f;
  float w = 0.0f;
  odometry_.correct_twist(in.v_mps, in.omega_radps, in.dt_s, &v, &w);
  const estimator::MotionNoise noise = odometry_.with_uncertainty(config_.motion);
  if (config_.mode == estimator::Mode::kFastSlam2) motion_cov_.add_twist(v, w, in.dt_s, noise);
  return add_motion(in.stamp_us, 1, v, w, in.dt_s, noise);
}

Status ParticleFilterCuda::update(const estimator::Scan& scan) {
  if (!initialized_) return Status::kNotInitialized;
  if (failed_) return Status::kBackendError;
  if (scan.count < 0) {
    stats_.rejected_inputs++;
    return Status::kInvalidArgument;
  }
  ++step_;
  ++scan_index_;
  StepIn* in = dev_->host_in;
  const int32_t skipped = estimator::make_scan_context(scan, config_.sensor, scan_index_, &in->sc);
  stats_.rejected_observations += static_cast<uint64_t>(skipped);
  if (scan.count > estimator::kMaxObservations) {
    stats_.rejected_observations += static_cast<uint64_t>(scan.count - estimator::kMaxObservations);
  }
  // The systematic grid's random words from the CPU backend's key (block 0, words 0 and 1).
  const estimator::RngKey key{config_.seed, step_, 0u, estimator::RngStream::kResample};
  const r123::Philox4x32::ctr_type r = estimator::rng_block(key, 0);
  in->sys_hi = r.v[0];
  in->sys_lo = r.v[1];
  in->update_step = step_;
  in->n_motion = pending_motions_;
  // FastSLAM 2.0's motion prior since the last update and the key of its pose draws.
  motion_cov_.packed(in->sc.motion_cov);
  in->sc.rng_seed = config_.seed;
  in->sc.rng_step = step_;
  motion_cov_.reset();
  // Archived poles near the scanner, less those the best particle carries (as the CPU backend),
  // and the adapted measurement sigmas.
  site_.recall(recall_sensor_, config_.sensor.max_range_m + config_.site.recall_margin_m,
               estimate_.map, estimate_.landmark_count, &in->sc.recall);
  const estimator::UpdateParams scaled = noise_.scaled(dev_->st.params);
  in->sigma_range_m = scaled.sigma_range_m;
  in->sigma_range_rel = scaled.sigma_range_rel;
  in->sigma_bearing_rad = scaled.sigma_bearing_rad;
  const bool timed_predict = pending_motions_ > 0;
  const Status s = run_graph(pending_motions_ > 0 ? kGraphPredictUpdate : kGraphUpdate);
  if (s != Status::kOk) return s;
  pending_motions_ = 0;
  const StepOut& o = *dev_->host_out;
  read_pose();
  estimate_.stamp_us = scan.stamp_us;
  estimate_.neff = o.neff;
  estimate_.resampled = o.resampled != 0;
  // After resampling the best particle keeps its slot if it survived, else slot 0 is reported.
  estimate_.best_particle = o.resampled ? o.new_best : o.best;
  const int32_t n =
      o.landmark_count < estimator::kMaxLandmarks ? o.landmark_count : estimator::kMaxLandmarks;
  estimate_.landmark_count = n;
  for (int32_t k = 0; k < n; ++k) estimate_.map[k] = o.map[k];
  stats_.map_full_drops += o.drops;
  stats_.map_full_evictions += o.evictions;
  stats_.site_recalls += o.recalls;
  // The site map merges the best particle's map from its own pose (as the CPU backend).
  {
    float sn;
    float cs;
    estimator::ps_sincos(o.best_pose.theta_rad, &sn, &cs);
    recall_sensor_ = estimator::sensor_pose(o.best_pose, cs, sn, dev_->st.params);
    site_.merge(estimate_.map, estimate_.landmark_count, recall_sensor_, dev_->st.params,
                config_.fastslam.same_pole_m, scan_index_);
  }
  noise_.observe(o.best_stats);
  odometry_.observe(o.best_pose);
  estimate_.odometry_distance_scale = static_cast<float>(odometry_.distance_scale());
  estimate_.odometry_turn_scale = static_cast<float>(odometry_.turn_scale());
  estimate_.noise_scale_range = noise_.range_scale();
  estimate_.noise_scale_bearing = noise_.bearing_scale();
  if (o.resampled) stats_.resamples++;
  stats_.updates++;
  if (stage_timing_) return read_stage_times(timed_predict, o.resampled != 0);
  return Status::kOk;
}

Status ParticleFilterCuda::read_stage_times(bool with_predict, bool resampled) {
  float ms[4] = {0.0f, 0.0f, 0.0f, 0.0f};
  for (int k = 0; k < 4; ++k) {
    PS_CUDA_CHECK(cudaEventElapsedTime(&ms[k], dev_->ev[k], dev_->ev[k + 1]));
  }
  stages_.predict_us = with_predict ? 1e3 * ms[0] : 0.0;
  stages_.update_us = 1e3 * ms[1];
  stages_.weights_us = 1e3 * ms[2];
  stages_.resample_us = 1e3 * ms[3];
  stages_.resampled = resampled;
  have_stages_ = true;
  return Status::kOk;
}

bool ParticleFilterCuda::stage_times(StageTimes* out) const {
  if (!stage_timing_ || !have_stages_ || out == nullptr) return false;
  *out = stages_;
  return true;
}

const estimator::Estimate& ParticleFilterCuda::estimate() const {
  // A failure here is recorded in last_error() and makes the next step return kBackendError.
  if (initialized_ && !failed_) (void)flush_motions();
  return estimate_;
}

Status ParticleFilterCuda::check_download(const void* out, int32_t count) const {
  if (!initialized_) return Status::kNotInitialized;
  if (failed_) return Status::kBackendError;
  if (out == nullptr || count < 0 || count > config_.particles) return Status::kInvalidArgument;
  return flush_motions();  // the particles as the calls so far left them
}

Status ParticleFilterCuda::download_particles(estimator::Particle* out, int32_t count) const {
  const Status s = check_download(out, count);
  if (s != Status::kOk) return s;
  // Diagnostics only, never a step: the record buffer is allocated at the first download.
  if (dev_->records == nullptr) {
    PS_CUDA_CHECK(cudaMalloc(reinterpret_cast<void**>(&dev_->records),
                             sizeof(estimator::Particle) * size_t(config_.particles)));
  }
  PS_CUDA_CHECK(enqueue_records(dev_->b, dev_->records, count, dev_->stream));
  PS_CUDA_CHECK(cudaMemcpyAsync(out, dev_->records, sizeof(estimator::Particle) * size_t(count),
                                cudaMemcpyDeviceToHost, dev_->stream));
  PS_CUDA_CHECK(cudaStreamSynchronize(dev_->stream));
  return Status::kOk;
}

Status ParticleFilterCuda::download_ancestors(int32_t* out, int32_t count) const {
  const Status s = check_download(out, count);
  if (s != Status::kOk) return s;
  PS_CUDA_CHECK(
      cudaMemcpy(out, dev_->b.ancestor, sizeof(int32_t) * size_t(count), cudaMemcpyDeviceToHost));
  return Status::kOk;
}

Status ParticleFilterCuda::download_weights(double* out, int32_t count) const {
  const Status s = check_download(out, count);
  if (s != Status::kOk) return s;
  DevState st{};
  PS_CUDA_CHECK(cudaMemcpy(&st, dev_->b.state, sizeof(DevState), cudaMemcpyDeviceToHost));
  PS_CUDA_CHECK(cudaMemcpy(out, dev_->b.e, sizeof(double) * size_t(count), cudaMemcpyDeviceToHost));
  for (int32_t i = 0; i < count; ++i) out[i] *= st.scale;  // exactly the weights the GPU uses
  return Status::kOk;
}

}  // namespace poleslam::cuda_backend
