// estimator/filter.hpp: the filter interface shared by the CPU and CUDA backends.
//
// Lifecycle: construct -> init(config) (the only call that allocates) -> any number of
// predict()/update() steps -> destroy. A step never allocates, never throws and never blocks on
// I/O. One thread drives a filter; the CPU backend fans out to its own worker threads.
//
// Bad input (NaN, negative dt, impossible ranges) is rejected with kInvalidArgument and counted
// in FilterStats; the estimate is left untouched.
#pragma once

#include <cstdint>

#include "estimator/config.hpp"
#include "estimator/site_map.hpp"
#include "estimator/status.hpp"
#include "estimator/types.hpp"

namespace poleslam::estimator {

struct FilterStats {
  uint64_t predictions = 0;
  uint64_t updates = 0;
  uint64_t resamples = 0;
  uint64_t rejected_inputs = 0;        ///< predict/update calls refused for bad values
  uint64_t rejected_observations = 0;  ///< single observations refused (NaN, out of range)
  uint64_t map_full_drops = 0;         ///< new landmarks dropped by MapFullPolicy (all particles)
  uint64_t map_full_evictions = 0;     ///< landmarks evicted for a new one (all particles)
  uint64_t site_recalls = 0;           ///< site-map poles restored into particles (all particles)
};

class Filter {
 public:
  virtual ~Filter() = default;

  /// Allocates all storage for config.particles particles and resets them to the initial pose.
  /// @return kOk, kInvalidArgument (see validate()), kOutOfMemory or kBackendError.
  virtual Status init(const FilterConfig& config) = 0;

  /// Restarts from `pose` with empty maps, keeping the storage (no allocation).
  virtual Status reset(const Pose2& pose) = 0;

  /// Motion update from wheel increments (thesis section 3.2).
  virtual Status predict(const WheelInput& input) = 0;
  /// Motion update from a body twist.
  virtual Status predict(const TwistInput& input) = 0;

  /// Measurement update: association, landmark update, weighting, pruning and (when Neff is
  /// low) resampling. Observations with invalid values are skipped and counted.
  virtual Status update(const Scan& scan) = 0;

  /// Latest estimate (valid after init). The reference stays valid until the next call.
  virtual const Estimate& estimate() const = 0;
  virtual const FilterStats& stats() const = 0;
  /// Every pole the filter has confirmed (see site_map.hpp), merged from the most likely
  /// particle after each update. The reference stays valid until the next call.
  virtual const SiteMap& site_map() const = 0;
  virtual const FilterConfig& config() const = 0;
  /// "cpu" or "cuda".
  virtual const char* backend_name() const = 0;
};

}  // namespace poleslam::estimator
