// cuda/src/particle_filter_cuda.cpp: host side of the CUDA backend (plain C++ over the CUDA
// runtime API; the kernels are in filter_kernels.cu).
#include "cuda_backend/particle_filter_cuda.hpp"

#include <cuda_runtime_api.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>

#include "estimator/angle.hpp"
#include "estimator/step_setup.hpp"
#include "filter_kernels.hpp"

// Every CUDA call goes through this: on failure the filter records the call, the CUDA error,
// file and line (last_error()), becomes failed, and the calling function returns kBackendError.
#define PS_CUDA_CHECK(call)                                                   \
  do {                                                                        \
    const cudaError_t ps_cuda_err_ = (call);                                  \
    if (ps_cuda_err_ != cudaSuccess) {                                        \
      return fail(static_cast<int>(ps_cuda_err_), #call, __FILE__, __LINE__); \
    }                                                                         \
  } while (0)

namespace poleslam::cuda_backend {

using estimator::Status;

namespace {

// Same input limits as the CPU backend (particle_filter_cpu.cpp).
constexpr float kMaxWheelIncrementRad = 1000.0f;
constexpr float kMaxTwistDtS = 10.0f;

}  // namespace

struct ParticleFilterCuda::Device {
  cudaStream_t stream = nullptr;
  // Stage timing: predict start/end, update start, then launch_update's three marks.
  cudaEvent_t ev[6] = {};
  DeviceBuffers b{};
  StepOut* host_out = nullptr;  // pinned: the one device-to-host copy of a step lands here
};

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
  const char* base = std::strrchr(file, '/');
  std::snprintf(last_error_, sizeof(last_error_), "%s failed: %s (%s:%d)", call,
                cudaGetErrorString(static_cast<cudaError_t>(code)), base ? base + 1 : file, line);
  failed_ = true;
  return Status::kBackendError;
}

void ParticleFilterCuda::release() {
  initialized_ = false;
  pending_predict_ = false;
  if (dev_ == nullptr) return;
  // Teardown: errors are ignored (nothing useful to do with them in a destructor).
  DeviceBuffers& b = dev_->b;
  if (dev_->stream) cudaStreamSynchronize(dev_->stream);
  void* ptrs[] = {b.cur,      b.e,       b.cdf_loc, b.cdf_off, b.count, b.plan_loc, b.plan_off,
                  b.ancestor, b.moments, b.fixed,   b.maxp,    b.state, b.out};
  for (void* p : ptrs) {
    if (p) cudaFree(p);
  }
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
  predict_timed_ = false;
  config_ = config;
  params_ = estimator::make_update_params(config);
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
  const size_t staged_blocks = static_cast<size_t>((m + kStagedThreads - 1) / kStagedThreads);
  // Update-kernel variant (docs/cuda_backend.md): POLESLAM_CUDA_UPDATE=direct|staged, for
  // measuring both on one build; the default is the faster one on the H100.
  const char* variant = std::getenv("POLESLAM_CUDA_UPDATE");
  b.staged = variant != nullptr && std::strcmp(variant, "direct") == 0 ? 0 : 1;
  PS_CUDA_CHECK(cudaStreamCreateWithFlags(&dev_->stream, cudaStreamNonBlocking));
  for (cudaEvent_t& e : dev_->ev) PS_CUDA_CHECK(cudaEventCreate(&e));

  // Allocation failures are kOutOfMemory (not sticky: the error is cleared).
  struct Alloc {
    void** ptr;
    size_t bytes;
  };
  const Alloc allocs[] = {
      {reinterpret_cast<void**>(&b.cur), sizeof(estimator::Particle) * m},
      {reinterpret_cast<void**>(&b.e), sizeof(double) * m},
      {reinterpret_cast<void**>(&b.cdf_loc), sizeof(uint64_t) * m},
      {reinterpret_cast<void**>(&b.cdf_off), sizeof(uint64_t) * blocks},
      {reinterpret_cast<void**>(&b.count), sizeof(int32_t) * m},
      {reinterpret_cast<void**>(&b.plan_loc), sizeof(uint64_t) * m},
      {reinterpret_cast<void**>(&b.plan_off), sizeof(uint64_t) * blocks},
      {reinterpret_cast<void**>(&b.ancestor), sizeof(int32_t) * m},
      {reinterpret_cast<void**>(&b.fixed), sizeof(FixedPartial) * blocks},
      {reinterpret_cast<void**>(&b.moments), sizeof(Moments) * blocks},
      {reinterpret_cast<void**>(&b.maxp), sizeof(MaxPartial) * staged_blocks},
      {reinterpret_cast<void**>(&b.state), sizeof(DevState)},
      {reinterpret_cast<void**>(&b.out), sizeof(StepOut)},
  };
  for (const Alloc& a : allocs) {
    if (a.bytes == 0) continue;
    const cudaError_t err = cudaMalloc(a.ptr, a.bytes);
    if (err == cudaErrorMemoryAllocation) {
      cudaGetLastError();
      std::snprintf(last_error_, sizeof(last_error_), "cudaMalloc of %zu bytes: out of memory",
                    a.bytes);
      release();
      return Status::kOutOfMemory;
    }
    PS_CUDA_CHECK(err);
  }
  const cudaError_t herr =
      cudaMallocHost(reinterpret_cast<void**>(&dev_->host_out), sizeof(StepOut));
  if (herr == cudaErrorMemoryAllocation) {
    cudaGetLastError();
    release();
    return Status::kOutOfMemory;
  }
  PS_CUDA_CHECK(herr);
  // Zeroed like the CPU backend's value-initialised buffers: unused landmark slots are 0, so
  // particle bytes are reproducible; the tickets start at 0.
  // The copy counts are 0 between resamplings (k_fill restores it).
  PS_CUDA_CHECK(cudaMemsetAsync(b.cur, 0, sizeof(estimator::Particle) * m, dev_->stream));
  PS_CUDA_CHECK(cudaMemsetAsync(b.count, 0, sizeof(int32_t) * m, dev_->stream));
  PS_CUDA_CHECK(cudaMemsetAsync(b.state, 0, sizeof(DevState), dev_->stream));
  PS_CUDA_CHECK(cudaMemsetAsync(b.out, 0, sizeof(StepOut), dev_->stream));
  initialized_ = true;
  return reset(config.initial_pose);
}

Status ParticleFilterCuda::collect(bool full) const {
  (void)full;
  PS_CUDA_CHECK(cudaStreamSynchronize(dev_->stream));
  const StepOut& o = *dev_->host_out;
  estimate_.pose = o.pose;
  estimate_.cov[0][0] = o.cov[0];
  estimate_.cov[0][1] = estimate_.cov[1][0] = o.cov[1];
  estimate_.cov[0][2] = estimate_.cov[2][0] = o.cov[2];
  estimate_.cov[1][1] = o.cov[3];
  estimate_.cov[1][2] = estimate_.cov[2][1] = o.cov[4];
  estimate_.cov[2][2] = o.cov[5];
  if (!full) {  // a predict: pose and covariance only (the CPU backend's compute_estimate())
    estimate_.stamp_us = pending_stamp_us_;
    estimate_.resampled = false;
    pending_predict_ = false;
    return Status::kOk;
  }
  estimate_.neff = o.neff;
  estimate_.resampled = o.resampled != 0;
  // After resampling the best particle keeps its slot if it survived, else slot 0 is reported.
  estimate_.best_particle = o.resampled ? o.new_best : o.best;
  const int32_t n =
      o.landmark_count < estimator::kMaxLandmarks ? o.landmark_count : estimator::kMaxLandmarks;
  estimate_.landmark_count = n;
  for (int32_t k = 0; k < n; ++k) estimate_.map[k] = o.map[k];
  pending_predict_ = false;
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
  stats_ = estimator::FilterStats{};
  estimator::Pose2 start = pose;
  start.theta_rad = estimator::wrap_angle(pose.theta_rad);
  PS_CUDA_CHECK(launch_init(dev_->b, start, config_.initial_sigma_xy_m,
                            config_.initial_sigma_theta_rad, config_.seed, dev_->stream));
  PS_CUDA_CHECK(launch_copy_out(dev_->b, dev_->host_out, dev_->stream));
  estimate_ = estimator::Estimate{};
  const Status s = collect(true);
  if (s != Status::kOk) return s;
  estimate_.stamp_us = 0;
  estimate_.neff = config_.particles;
  estimate_.best_particle = 0;
  estimate_.resampled = false;
  estimate_.landmark_count = 0;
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
  ++step_;
  if (stage_timing_) PS_CUDA_CHECK(cudaEventRecord(dev_->ev[0], dev_->stream));
  PS_CUDA_CHECK(launch_predict_wheels(dev_->b, in.left_rad, in.right_rad, config_.geometry,
                                      config_.motion, config_.mode, config_.seed, step_,
                                      estimate_.best_particle, dev_->stream));
  if (stage_timing_) PS_CUDA_CHECK(cudaEventRecord(dev_->ev[1], dev_->stream));
  predict_timed_ = stage_timing_;
  PS_CUDA_CHECK(launch_copy_out(dev_->b, dev_->host_out, dev_->stream));
  pending_predict_ = true;
  pending_stamp_us_ = in.stamp_us;
  stats_.predictions++;
  return Status::kOk;
}

Status ParticleFilterCuda::predict(const estimator::TwistInput& in) {
  if (!initialized_) return Status::kNotInitialized;
  if (failed_) return Status::kBackendError;
  if (!std::isfinite(in.v_mps) || !std::isfinite(in.omega_radps) || !std::isfinite(in.dt_s) ||
      in.dt_s <= 0.0f || in.dt_s > kMaxTwistDtS) {
    stats_.rejected_inputs++;
    return Status::kInvalidArgument;
  }
  ++step_;
  if (stage_timing_) PS_CUDA_CHECK(cudaEventRecord(dev_->ev[0], dev_->stream));
  PS_CUDA_CHECK(launch_predict_twist(dev_->b, in.v_mps, in.omega_radps, in.dt_s, config_.motion,
                                     config_.mode, config_.seed, step_, estimate_.best_particle,
                                     dev_->stream));
  if (stage_timing_) PS_CUDA_CHECK(cudaEventRecord(dev_->ev[1], dev_->stream));
  predict_timed_ = stage_timing_;
  PS_CUDA_CHECK(launch_copy_out(dev_->b, dev_->host_out, dev_->stream));
  pending_predict_ = true;
  pending_stamp_us_ = in.stamp_us;
  stats_.predictions++;
  return Status::kOk;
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
  // The scan context travels as a kernel parameter (__grid_constant__): no staging copy.
  estimator::ScanContext sc{};
  const int32_t skipped = estimator::make_scan_context(scan, config_.sensor, scan_index_, &sc);
  stats_.rejected_observations += static_cast<uint64_t>(skipped);
  if (scan.count > estimator::kMaxObservations) {
    stats_.rejected_observations += static_cast<uint64_t>(scan.count - estimator::kMaxObservations);
  }
  const double ratio = config_.mode == estimator::Mode::kThesis
                           ? 0.5
                           : static_cast<double>(config_.fastslam.resample_neff_ratio);
  if (stage_timing_) PS_CUDA_CHECK(cudaEventRecord(dev_->ev[2], dev_->stream));
  PS_CUDA_CHECK(launch_update(dev_->b, sc, params_, config_.mode, ratio, config_.seed, step_,
                              config_.fastslam.confirm_seen, dev_->host_out, dev_->stream,
                              stage_timing_ ? dev_->ev + 3 : nullptr));
  const bool predict_timed = predict_timed_ && pending_predict_;
  const Status s = collect(true);
  if (s != Status::kOk) return s;
  const StepOut& o = *dev_->host_out;
  if (stage_timing_) {
    const Status t = read_stage_times(predict_timed, o.resampled != 0);
    if (t != Status::kOk) return t;
  }
  estimate_.stamp_us = scan.stamp_us;
  stats_.map_full_drops += o.drops;
  stats_.map_full_evictions += o.evictions;
  if (o.resampled) stats_.resamples++;
  stats_.updates++;
  return Status::kOk;
}

Status ParticleFilterCuda::read_stage_times(bool with_predict, bool resampled) {
  float ms[5] = {0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
  if (with_predict) PS_CUDA_CHECK(cudaEventElapsedTime(&ms[0], dev_->ev[0], dev_->ev[1]));
  for (int k = 0; k < 3; ++k) {
    PS_CUDA_CHECK(cudaEventElapsedTime(&ms[k + 1], dev_->ev[k + 2], dev_->ev[k + 3]));
  }
  stages_.predict_us = 1e3 * ms[0];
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
  if (pending_predict_ && !failed_ && dev_ != nullptr) (void)collect(false);
  return estimate_;
}

Status ParticleFilterCuda::download_particles(estimator::Particle* out, int32_t count) const {
  if (!initialized_) return Status::kNotInitialized;
  if (failed_) return Status::kBackendError;
  if (out == nullptr || count < 0 || count > config_.particles) return Status::kInvalidArgument;
  PS_CUDA_CHECK(cudaStreamSynchronize(dev_->stream));
  PS_CUDA_CHECK(cudaMemcpy(out, dev_->b.cur, sizeof(estimator::Particle) * size_t(count),
                           cudaMemcpyDeviceToHost));
  return Status::kOk;
}

Status ParticleFilterCuda::download_ancestors(int32_t* out, int32_t count) const {
  if (!initialized_) return Status::kNotInitialized;
  if (failed_) return Status::kBackendError;
  if (out == nullptr || count < 0 || count > config_.particles) return Status::kInvalidArgument;
  PS_CUDA_CHECK(cudaStreamSynchronize(dev_->stream));
  PS_CUDA_CHECK(
      cudaMemcpy(out, dev_->b.ancestor, sizeof(int32_t) * size_t(count), cudaMemcpyDeviceToHost));
  return Status::kOk;
}

Status ParticleFilterCuda::download_weights(double* out, int32_t count) const {
  if (!initialized_) return Status::kNotInitialized;
  if (failed_) return Status::kBackendError;
  if (out == nullptr || count < 0 || count > config_.particles) return Status::kInvalidArgument;
  PS_CUDA_CHECK(cudaStreamSynchronize(dev_->stream));
  DevState st{};
  PS_CUDA_CHECK(cudaMemcpy(&st, dev_->b.state, sizeof(DevState), cudaMemcpyDeviceToHost));
  PS_CUDA_CHECK(cudaMemcpy(out, dev_->b.e, sizeof(double) * size_t(count), cudaMemcpyDeviceToHost));
  for (int32_t i = 0; i < count; ++i) out[i] *= st.scale;  // exactly the weights the GPU uses
  return Status::kOk;
}

}  // namespace poleslam::cuda_backend
