// cuda/src/loc_kernels.hpp: the localiser's weighing kernel (loc_kernels.cu), callable from plain
// C++ (loc_weigher_cuda.cpp).
#pragma once

#include <cuda_runtime_api.h>

#include <cstdint>

#include "estimator/localizer_steps.hpp"
#include "estimator/scan_context.hpp"

namespace poleslam::cuda_backend {

/// For i in [0, m): log_lik[i] = loc_scan_log_likelihood(particles[i].pose, scan, map, u, w,
/// &matched[i]), one thread per particle; `map` holds device pointers. Launch errors are returned.
cudaError_t enqueue_loc_weigh(const estimator::LocParticle* particles, int32_t m,
                              const estimator::LocScan& scan, const estimator::LocMapView& map,
                              const estimator::UpdateParams& u, const estimator::LocWeighParams& w,
                              float* log_lik, int32_t* matched, cudaStream_t stream);

}  // namespace poleslam::cuda_backend
