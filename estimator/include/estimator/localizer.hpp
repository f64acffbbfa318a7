// estimator/localizer.hpp: localisation on a fixed, saved map (Monte Carlo localisation), the
// CPU implementation of estimator::Filter for a robot that does not map.
//
// Particles carry a pose only; one shared, read-only map of up to
// LocalisationParams::map_capacity poles (far more than the kMaxLandmarks slots of a SLAM
// particle) with a uniform grid index, so an observation meets only the poles near it. Weighting
// (localizer_steps.hpp): per observation the best pole within a Mahalanobis gate, else an outlier
// floor. Motion: the SLAM filters' models and RNG keys; odometry calibration as in SLAM.
// Low-variance (systematic) resampling on fixed-point weights when Neff < resample_neff_ratio M
// (resample.hpp). Start: tracking from initial_pose, or global localisation (loc_global_start).
// A `converged` flag (the cloud's sd below loc_converged_sigma_*) and the time it took.
//
// config.mode is ignored (there is no map to build); the motion is the exact arc. The weighing
// (every particle against the map, the step's hot loop) runs on the CPU worker pool, or on the
// LocWeigher handed to the constructor (loc_weigher.hpp: cuda_backend::make_loc_weigher_cuda()
// for the GPU, bit-identical results); everything else runs here on the host.
//
// Memory: init() allocates the particles, the weights, the map (map_capacity poles) and its grid
// (a fixed number of cells); set_map() copies into that storage. Nothing allocates afterwards.
// Threads: config.threads workers; every draw is keyed by (seed, step, particle) and every sum
// is taken in a fixed block order, so results are bit-identical for any thread count.
// Errors: status codes; bad inputs are refused and counted (FilterStats, LocalizerStats).
#pragma once

#include <cstdint>
#include <memory>

#include "estimator/filter.hpp"
#include "estimator/loc_weigher.hpp"
#include "estimator/localizer_steps.hpp"
#include "estimator/odometry_calibration.hpp"
#include "estimator/scan_context.hpp"
#include "estimator/site_map.hpp"
#include "estimator/worker_pool.hpp"

namespace poleslam::estimator {

/// Where localisation stands (valid after init).
struct LocalizerState {
  bool global = false;     ///< the current start was global
  bool converged = false;  ///< the cloud is within the loc_converged_sigma_* thresholds now
  bool ever_converged = false;
  uint64_t start_stamp_us = 0;      ///< stamp of the first step after the (re)start
  uint64_t converged_stamp_us = 0;  ///< stamp of the first converged update (0: not yet)
  int32_t updates_to_converge = 0;  ///< updates until then (0: not yet)
  int32_t map_poles = 0;            ///< poles of the map in use
  /// Observations of the latest scan the best particle matched with the sharp likelihood (no
  /// widening), and that fraction smoothed over scans.
  int32_t matched_last = 0;
  float match_fraction = 0.0f;
  int32_t lost_scans = 0;       ///< consecutive updates converged-then-lost
  int32_t relocalisations = 0;  ///< automatic global restarts since the last reset

  int32_t observations_last = 0;
};

struct LocalizerStats {
  uint64_t observations = 0;          ///< valid observations weighed
  uint64_t matched_observations = 0;  ///< of those, matched to a pole by the best particle
  uint64_t outlier_observations = 0;  ///< of those, the best particle's outliers (clutter)
  uint64_t rejected_maps = 0;         ///< set_map() calls refused (bad values, capacity)
  uint64_t restarts = 0;              ///< reset() / reset_global() calls (and relocalisations)
  uint64_t relocalisations = 0;       ///< automatic global restarts (loc_relocalise_after_scans)
};

struct WeightBlock;  // estimator/src/weighted_cloud.hpp
struct CloudBuffers;

class Localizer final : public Filter {
 public:
  Localizer();
  /// Weighs on `weigher` (owned; null: the CPU worker pool).
  explicit Localizer(std::unique_ptr<LocWeigher> weigher);
  ~Localizer() override;

  /// Allocates everything (particles, map of config.localisation.map_capacity poles, grid; the
  /// weigher's storage) and starts with an empty map (every observation an outlier) per the
  /// configured start mode. kBackendError: the weigher failed (weigher_error() says why).
  Status init(const FilterConfig& config) override;
  /// Tracking restart from `pose`, spread by initial_sigma_* (keeps the map).
  Status reset(const Pose2& pose) override;
  /// Global restart: particles uniform over the map's bounding box plus loc_global_margin_m and
  /// every heading. kInvalidArgument without a map.
  Status reset_global();
  /// Replaces the map with `poles[0, count)` (world frame; position, covariance, id used), builds
  /// the grid and restarts as configured (global, or tracking from config().initial_pose). No
  /// allocation. @return kOk; kNotInitialized; kCapacity (count > map_capacity) or
  /// kInvalidArgument (a non-finite position, a covariance that is not positive semi-definite),
  /// both counted in rejected_maps, the old map kept; kBackendError: the weigher could not take
  /// the map (the localiser is then unusable until init() again).
  Status set_map(const SiteLandmark* poles, int32_t count);

  Status predict(const WheelInput& input) override;
  Status predict(const TwistInput& input) override;
  /// kBackendError: the weigher failed; the particles, weights and estimate are as before the
  /// scan (counted in rejected_inputs).
  Status update(const Scan& scan) override;
  const Estimate& estimate() const override;
  const FilterStats& stats() const override { return stats_; }
  /// The map in use (assigned, never merged into).
  const SiteMap& site_map() const override { return site_; }
  const FilterConfig& config() const override { return config_; }
  const char* backend_name() const override {
    return weigher_ ? weigher_->backend_name() : "cpu";
  }
  /// The weigher's last failure in words ("" for none, or without a weigher).
  const char* weigher_error() const { return weigher_ ? weigher_->last_error() : ""; }

  const LocalizerState& state() const { return state_; }
  const LocalizerStats& localizer_stats() const { return lstats_; }
  const LocParticle* particles() const { return particles_.get(); }
  int32_t particle_count() const { return config_.particles; }
  /// The map as the per-particle code sees it (poles sorted by grid cell).
  const LocMapView& map_view() const { return map_; }
  /// The grid's cell width for the current map (m).
  float grid_cell_m() const { return map_.inv_cell_m > 0.0f ? 1.0f / map_.inv_cell_m : 0.0f; }

 private:
  /// The weight buffers as weighted_cloud.hpp takes them (internal).
  CloudBuffers cloud() const;
  template <typename Motion>
  Status run_motion(uint64_t stamp_us, Motion motion);
  void compute_estimate();
  void resample();
  void roughen(float sigma_xy, float sigma_th);
  LocWeighParams weigh_params(float extra_var_m2, float extra_theta_var) const;
  void build_grid(float max_pole_var);
  void restart_common(bool global);
  void relocalise();
  void note_convergence(uint64_t stamp_us);

  FilterConfig config_;
  UpdateParams params_{};
  bool initialized_ = false;
  uint64_t step_ = 0;
  uint32_t scan_index_ = 0;
  std::unique_ptr<LocParticle[]> particles_;
  std::unique_ptr<double[]> weights_;
  std::unique_ptr<uint64_t[]> fixed_;
  std::unique_ptr<int32_t[]> copy_count_;
  std::unique_ptr<int32_t[]> copy_src_;
  std::unique_ptr<int32_t[]> copy_dst_;
  std::unique_ptr<int32_t[]> matched_;     ///< per particle: observations matched this scan
  std::unique_ptr<LocWeigher> weigher_;    ///< null: weigh on pool_
  std::unique_ptr<float[]> log_lik_;       ///< the weigher's output (with a weigher only)
  bool weigher_ok_ = true;                 ///< false after a failed set_map on the weigher
  std::unique_ptr<WeightBlock[]> blocks_;  ///< per-block partial sums of the reductions
  int32_t block_count_ = 0;
  // The map: poles sorted by grid cell (SoA), their ids, and the cell index.
  int32_t capacity_ = 0;
  int32_t cell_capacity_ = 0;
  std::unique_ptr<float[]> px_, py_, pxx_, pxy_, pyy_;
  std::unique_ptr<int32_t[]> cell_start_;
  std::unique_ptr<int32_t[]> pole_cell_;    ///< scratch of set_map: each input pole's cell
  std::unique_ptr<SiteLandmark[]> sorted_;  ///< scratch of set_map: the poles in grid order
  LocMapView map_{};
  float box_[4] = {0, 0, 0, 0};  ///< map bounding box x0, y0, x1, y1
  ScanContext scan_{};
  LocScan loc_scan_{};
  SiteMap site_;
  OdometryCalibrator odometry_;
  WorkerPool pool_;
  Estimate estimate_{};
  bool estimate_dirty_ = false;
  FilterStats stats_{};
  LocalizerState state_{};
  LocalizerStats lstats_{};
};

}  // namespace poleslam::estimator
