// estimator/loc_weigher.hpp: where the localiser weighs its particles.
//
// Monte Carlo localisation spends nearly all of its time in one loop: every particle's scan log
// likelihood against the shared map (loc_scan_log_likelihood, localizer_steps.hpp). Global
// localisation needs the most particles (a cloud over the whole site), so that loop is what a
// GPU is for; the rest of a step (motion, normalisation, resampling, the estimate) is a few
// passes over 16 bytes per particle and stays with estimator::Localizer on the host, in its fixed
// block order. A LocWeigher is that one loop on some device. Without one the Localizer runs it on
// its CPU worker pool; cuda_backend::make_loc_weigher_cuda() gives the GPU's. Both run the same
// __host__ __device__ function without contraction, so their results are bit-identical
// (tests/cuda/test_cuda_localizer.cpp).
//
// Ownership: the Localizer owns its weigher. Memory: init() may allocate; set_map() and weigh()
// do not. Errors: status codes; last_error() has the device's words. Threads: the Localizer's
// driving thread only.
#pragma once

#include <cstdint>

#include "estimator/localizer_steps.hpp"
#include "estimator/scan_context.hpp"
#include "estimator/status.hpp"

namespace poleslam::estimator {

class LocWeigher {
 public:
  virtual ~LocWeigher() = default;

  /// Storage for `particles` particles and a map of up to `poles` poles in up to `cells` grid
  /// cells. @return kOk, kOutOfMemory or kBackendError.
  virtual Status init(int32_t particles, int32_t poles, int32_t cells) = 0;

  /// The map changed: copy `map` (its poles, grid and cell index; within init's capacities).
  /// @return kOk, kCapacity (larger than init's) or kBackendError.
  virtual Status set_map(const LocMapView& map) = 0;

  /// For i in [0, m): log_lik[i] = loc_scan_log_likelihood(particles[i].pose, scan, the map, u,
  /// w, &matched[i]). m <= init's particles. @return kOk or kBackendError (outputs undefined).
  virtual Status weigh(const LocParticle* particles, int32_t m, const LocScan& scan,
                       const UpdateParams& u, const LocWeighParams& w, float* log_lik,
                       int32_t* matched) = 0;

  /// "cuda", ... (the Localizer's backend_name()).
  virtual const char* backend_name() const = 0;
  /// The last failure in words ("" when none).
  virtual const char* last_error() const { return ""; }
};

}  // namespace poleslam::estimator
