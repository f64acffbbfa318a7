// estimator/particle_filter_cpu.hpp: the CPU backend of estimator::Filter.
//
// Memory: init() allocates the particle array (resampling copies in place), the weight, index
// and tree arrays and the worker threads; nothing else is allocated afterwards.
// Threads: config.threads workers split particles into contiguous ranges. Every random draw is
// keyed by (seed, step, particle) and every sum is taken in a fixed block order, so the output
// is bit-identical for any thread count.
#pragma once

#include <cstdint>
#include <memory>

#include "estimator/filter.hpp"
#include "estimator/motion_cov.hpp"
#include "estimator/noise_adapt.hpp"
#include "estimator/odometry_calibration.hpp"
#include "estimator/particle.hpp"
#include "estimator/scan_context.hpp"
#include "estimator/sensor_pose.hpp"
#include "estimator/site_map.hpp"
#include "estimator/worker_pool.hpp"

namespace poleslam::estimator {

/// Instruction set of the CPU backend's measurement update. Every choice gives the same bits
/// (tests/estimator checks it); a wider one only takes less time.
enum class CpuIsa : uint8_t {
  kAuto = 0,      ///< the widest this CPU and build support
  kBaseline = 1,  ///< what the whole build targets (e.g. x86-64 with SSE2)
  kAvx2 = 2,      ///< x86-64 with AVX2 (built on x86-64 hosts with GCC or Clang)
};

const char* to_string(CpuIsa isa);

/// Whether `isa` can run here: built in, and (for kAvx2) the CPU has it. kAuto: always.
bool cpu_isa_available(CpuIsa isa);

struct WeightBlock;  // estimator/src/weighted_cloud.hpp
struct CloudBuffers;

class ParticleFilterCpu final : public Filter {
 public:
  /// `isa`: see CpuIsa; init() fails with kInvalidArgument if it is not available here.
  explicit ParticleFilterCpu(CpuIsa isa = CpuIsa::kAuto);
  ~ParticleFilterCpu() override;

  Status init(const FilterConfig& config) override;
  Status reset(const Pose2& pose) override;
  Status predict(const WheelInput& input) override;
  Status predict(const TwistInput& input) override;
  Status update(const Scan& scan) override;
  const Estimate& estimate() const override;
  const FilterStats& stats() const override { return stats_; }
  const SiteMap& site_map() const override { return site_; }
  const FilterConfig& config() const override { return config_; }
  const char* backend_name() const override { return "cpu"; }

  /// The instruction set the update runs with (resolved by init(); kAuto before).
  CpuIsa cpu_isa() const { return isa_; }

  /// Read access for tests and diagnostics (valid after init).
  const Particle* particles() const { return particles_; }
  const double* weights() const { return weights_.get(); }
  /// Source slot of every particle at the latest resampling (itself for a particle that kept its
  /// slot); the identity before the first.
  const int32_t* ancestors() const { return ancestors_.get(); }
  int32_t particle_count() const { return config_.particles; }

 private:
  /// The weight buffers as weighted_cloud.hpp takes them (internal).
  CloudBuffers cloud() const;
  /// One motion step: motion(particle, noise) for every particle, the noise keyed by
  /// (seed, step, i).
  template <typename Motion>
  Status run_motion(uint64_t stamp_us, Motion motion);
  void compute_estimate();
  void resample();
  void publish_map();
  /// Merges the best particle's map into the site map and notes its scanner pose (where the
  /// next update's recall list is taken).
  void update_site_map();

  CpuIsa requested_isa_ = CpuIsa::kAuto;
  CpuIsa isa_ = CpuIsa::kAuto;
  /// The loops of isa_ (estimator/src/isa/update_kernels.hpp); plain function pointers keep
  /// that header private.
  void (*update_range_)(Mode, Particle*, int32_t, int32_t, const ScanContext&, const UpdateParams&,
                        ParticleUpdateStats*) = nullptr;
  void (*motion_noise_)(uint64_t, uint64_t, int32_t, int32_t, float*, float*) = nullptr;
  FilterConfig config_;
  UpdateParams params_{};
  bool initialized_ = false;
  uint64_t step_ = 0;  ///< RNG step counter: one per predict/update call
  uint32_t scan_index_ = 0;
  std::unique_ptr<Particle[]> buf_a_;
  Particle* particles_ = nullptr;
  std::unique_ptr<int32_t[]> copy_count_;  ///< resampling: draws per particle
  std::unique_ptr<int32_t[]> copy_src_;    ///< resampling: (source, destination) of each copy
  std::unique_ptr<int32_t[]> copy_dst_;
  std::unique_ptr<int32_t[]> ancestors_;
  bool estimate_dirty_ = false;
  std::unique_ptr<double[]> weights_;
  std::unique_ptr<uint64_t[]> fixed_;  ///< fixed-point weights, then their CDF (resample.hpp)
  std::unique_ptr<int32_t[]> indices_;
  std::unique_ptr<ParticleUpdateStats[]> pstats_;
  std::unique_ptr<WeightBlock[]> blocks_;  ///< per-block partial sums of the reductions
  int32_t block_count_ = 0;
  ScanContext scan_{};
  SiteMap site_;
  NoiseAdapter noise_;
  MotionCovariance motion_cov_;  ///< FastSLAM 2.0: the motion since the last update
  OdometryCalibrator odometry_;
  SensorPose recall_sensor_{};  ///< the best particle's scanner after the latest update
  WorkerPool pool_;
  Estimate estimate_{};
  FilterStats stats_{};
};

}  // namespace poleslam::estimator
