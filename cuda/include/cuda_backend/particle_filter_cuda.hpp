// cuda_backend/particle_filter_cuda.hpp: the CUDA backend of estimator::Filter.
//
// Plain C++ (no CUDA types): callers need neither nvcc nor the CUDA headers.
//
// The backend runs the estimator's own __host__ __device__ per-particle functions
// (estimator/particle_steps.hpp) from thin kernels, with the CPU backend's step order, RNG keys
// (seed, step, particle, stream) and resampling rules, so the same particle gets the same noise
// on either backend. Design, kernels per step and tolerances: docs/cuda_backend.md.
//
// Memory: init() allocates every device buffer (the particles as one array per 32-bit word,
// resampled in place; weights and their fixed-point CDF, the copy plan, block partials, state) and
// the pinned host buffer the estimate comes back through, on one CUDA stream it creates. A step
// allocates nothing. Steps: each kind of step (motions only, update, motions + update) is a CUDA
// graph captured at init(): the inputs go up in one copy from a pinned buffer, the estimate,
// resampling decision and map come back in one copy to another, and the host waits once. predict()
// only validates and queues its input (up to 16): the next update() applies the queued motions and
// the update in one graph replay and one synchronisation; estimate() (and the downloads) apply
// queued motions first if there are any (then it waits for the GPU). Errors: every CUDA call is
// checked; a failure returns Status::kBackendError, last_error() names the call, file and line, and
// the filter stays failed (every later step returns kBackendError) until init() succeeds again. No
// exceptions. Threading: one thread drives a filter (as for every Filter); different filters may be
// used from different threads.
#pragma once

#include <cstdint>
#include <string>

#include "estimator/filter.hpp"
#include "estimator/motion_cov.hpp"
#include "estimator/noise_adapt.hpp"
#include "estimator/odometry_calibration.hpp"
#include "estimator/particle.hpp"
#include "estimator/scan_context.hpp"
#include "estimator/sensor_pose.hpp"
#include "estimator/site_map.hpp"

namespace poleslam::cuda_backend {

/// GPU time of each stage of the latest step [us], measured with device events between the
/// stages (only while stage timing is on: the events cost a little time themselves).
struct StageTimes {
  double predict_us = 0.0;   ///< motion (0 when the step had no predict)
  double update_us = 0.0;    ///< per-particle association, EKF, weight
  double weights_us = 0.0;   ///< weights, Neff, estimate, map, resampling decision
  double resample_us = 0.0;  ///< copy counts, copy plan and in-place copies (near 0 if none)
  bool resampled = false;
};

/// True when a CUDA device can be used (driver present, at least one device, a context can be
/// made). Otherwise false with *why (if non-null) saying what failed.
bool cuda_device_available(std::string* why);

class ParticleFilterCuda final : public estimator::Filter {
 public:
  ParticleFilterCuda();
  ~ParticleFilterCuda() override;
  ParticleFilterCuda(const ParticleFilterCuda&) = delete;
  ParticleFilterCuda& operator=(const ParticleFilterCuda&) = delete;

  estimator::Status init(const estimator::FilterConfig& config) override;
  estimator::Status reset(const estimator::Pose2& pose) override;
  estimator::Status predict(const estimator::WheelInput& input) override;
  estimator::Status predict(const estimator::TwistInput& input) override;
  estimator::Status update(const estimator::Scan& scan) override;
  /// Applies queued predict() inputs first (see above).
  const estimator::Estimate& estimate() const override;
  const estimator::FilterStats& stats() const override { return stats_; }
  const estimator::SiteMap& site_map() const override { return site_; }
  const estimator::FilterConfig& config() const override { return config_; }
  const char* backend_name() const override { return "cuda"; }

  /// "" when no CUDA call has failed, else "<call> failed: <cuda error> (file:line)".
  const char* last_error() const { return last_error_; }

  /// Diagnostics and tests: copies the first `count` particles / normalised weights to the
  /// host (waits for the GPU). The first download_particles() allocates a device buffer of
  /// `particles` records (never a step). @return kOk, kNotInitialized, kInvalidArgument (count out
  /// of range, null out) or kBackendError.
  estimator::Status download_particles(estimator::Particle* out, int32_t count) const;
  estimator::Status download_weights(double* out, int32_t count) const;
  /// Source slot of each of the first `count` particles at the latest resampling (itself for a
  /// particle that kept its slot; the identity before the first), as ParticleFilterCpu::ancestors.
  estimator::Status download_ancestors(int32_t* out, int32_t count) const;

  /// Stage timing (benchmarks): on from the next step (its graphs are captured again with device
  /// events between the stages). stage_times() gives the latest update's; false while timing is
  /// off or before the first timed update.
  void set_stage_timing(bool on) { stage_timing_ = on; }
  bool stage_times(StageTimes* out) const;

 private:
  struct Device;  // device pointers, stream and pinned buffers (CUDA types stay in the .cpp)

  estimator::Status fail(int code, const char* call, const char* file, int line) const;
  estimator::Status build_graphs();
  estimator::Status run_graph(int kind);
  estimator::Status add_motion(uint64_t stamp_us, int32_t twist, float a, float b, float c,
                               const estimator::MotionNoise& noise);
  /// Applies the queued motions (a motion-only graph) and reads their estimate.
  estimator::Status flush_motions() const;
  estimator::Status check_download(const void* out, int32_t count) const;
  void read_pose() const;
  estimator::Status read_stage_times(bool with_predict, bool resampled);
  void release();

  estimator::FilterConfig config_;
  bool initialized_ = false;
  mutable bool failed_ = false;
  int32_t pending_motions_ = 0;  ///< predict() inputs queued in the pinned input buffer
  uint64_t step_ = 0;
  uint32_t scan_index_ = 0;
  uint64_t pending_stamp_us_ = 0;
  Device* dev_ = nullptr;
  mutable estimator::Estimate estimate_{};
  estimator::FilterStats stats_{};
  estimator::SiteMap site_;
  estimator::NoiseAdapter noise_;
  estimator::OdometryCalibrator odometry_;
  estimator::MotionCovariance motion_cov_;  ///< FastSLAM 2.0's prior since the last update
  estimator::SensorPose recall_sensor_{};  ///< the best particle's scanner after the latest update
  mutable char last_error_[256] = {};
  bool stage_timing_ = false;
  StageTimes stages_{};
  bool have_stages_ = false;
};

}  // namespace poleslam::cuda_backend
