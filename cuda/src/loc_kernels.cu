// cuda/src/loc_kernels.cu: the localiser's weighing on the GPU: the estimator's own
// loc_scan_log_likelihood per particle (compiled with --fmad=false, as every kernel here, so it
// rounds as the CPU does).
#include "loc_kernels.hpp"

namespace poleslam::cuda_backend {
namespace {

constexpr int kLocThreads = 256;

// The scan and the parameters go by value (about 1 KB, in the kernel's constant parameter
// space): every thread reads the same observation at the same time, a broadcast.
__global__ void __launch_bounds__(kLocThreads)
    k_loc_weigh(const estimator::LocParticle* __restrict__ particles, int32_t m,
                const estimator::LocScan scan, const estimator::LocMapView map,
                const estimator::UpdateParams u, const estimator::LocWeighParams w,
                float* __restrict__ log_lik, int32_t* __restrict__ matched) {
  const int32_t i = static_cast<int32_t>(blockIdx.x * blockDim.x + threadIdx.x);
  if (i >= m) return;
  int32_t hits = 0;
  log_lik[i] = estimator::loc_scan_log_likelihood(particles[i].pose, scan, map, u, w, &hits);
  matched[i] = hits;
}

}  // namespace

cudaError_t enqueue_loc_weigh(const estimator::LocParticle* particles, int32_t m,
                              const estimator::LocScan& scan, const estimator::LocMapView& map,
                              const estimator::UpdateParams& u, const estimator::LocWeighParams& w,
                              float* log_lik, int32_t* matched, cudaStream_t stream) {
  if (m <= 0) return cudaSuccess;
  const unsigned blocks = static_cast<unsigned>((m + kLocThreads - 1) / kLocThreads);
  k_loc_weigh<<<blocks, kLocThreads, 0, stream>>>(particles, m, scan, map, u, w, log_lik,
                                                  matched);
  return cudaGetLastError();
}

}  // namespace poleslam::cuda_backend
