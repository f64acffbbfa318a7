// cuda/src/loc_weigher_cuda.cpp: host side of the GPU weigher (plain C++ over the CUDA runtime
// API; the kernel is in loc_kernels.cu).
#include "cuda_backend/loc_weigher_cuda.hpp"

#include <cuda_runtime_api.h>

#include "cuda_check.hpp"
#include "loc_kernels.hpp"

namespace poleslam::cuda_backend {
namespace {

using estimator::LocMapView;
using estimator::LocParticle;
using estimator::Status;

class LocWeigherCuda final : public estimator::LocWeigher {
 public:
  LocWeigherCuda() = default;
  ~LocWeigherCuda() override { release(); }
  LocWeigherCuda(const LocWeigherCuda&) = delete;
  LocWeigherCuda& operator=(const LocWeigherCuda&) = delete;

  Status init(int32_t particles, int32_t poles, int32_t cells) override {
    release();
    last_error_[0] = '\0';
    if (particles <= 0 || poles < 0 || cells <= 0) return Status::kInvalidArgument;
    PS_CUDA_CHECK(cudaStreamCreateWithFlags(&stream_, cudaStreamNonBlocking));
    const size_t m = static_cast<size_t>(particles);
    const size_t p = static_cast<size_t>(poles > 0 ? poles : 1);
    PS_CUDA_CHECK(cudaMalloc(reinterpret_cast<void**>(&particles_), m * sizeof(LocParticle)));
    PS_CUDA_CHECK(cudaMalloc(reinterpret_cast<void**>(&log_lik_), m * sizeof(float)));
    PS_CUDA_CHECK(cudaMalloc(reinterpret_cast<void**>(&matched_), m * sizeof(int32_t)));
    for (float*& a : pole_arrays_) {
      PS_CUDA_CHECK(cudaMalloc(reinterpret_cast<void**>(&a), p * sizeof(float)));
    }
    PS_CUDA_CHECK(cudaMalloc(reinterpret_cast<void**>(&cell_start_),
                             (static_cast<size_t>(cells) + 1) * sizeof(int32_t)));
    particle_capacity_ = particles;
    pole_capacity_ = poles;
    cell_capacity_ = cells;
    map_ = LocMapView{};
    have_map_ = false;
    return Status::kOk;
  }

  Status set_map(const LocMapView& map) override {
    if (stream_ == nullptr) return Status::kNotInitialized;
    const int64_t cells = static_cast<int64_t>(map.nx) * map.ny;
    if (map.count < 0 || map.count > pole_capacity_ || cells <= 0 || cells > cell_capacity_) {
      return Status::kCapacity;
    }
    const size_t n = static_cast<size_t>(map.count);
    const float* src[5] = {map.x_m, map.y_m, map.pxx, map.pxy, map.pyy};
    for (int a = 0; a < 5 && n > 0; ++a) {
      PS_CUDA_CHECK(cudaMemcpyAsync(pole_arrays_[a], src[a], n * sizeof(float),
                                    cudaMemcpyHostToDevice, stream_));
    }
    PS_CUDA_CHECK(cudaMemcpyAsync(cell_start_, map.cell_start,
                                  (static_cast<size_t>(cells) + 1) * sizeof(int32_t),
                                  cudaMemcpyHostToDevice, stream_));
    PS_CUDA_CHECK(cudaStreamSynchronize(stream_));
    map_ = estimator::loc_map_on(map, pole_arrays_[0], pole_arrays_[1], pole_arrays_[2],
                                 pole_arrays_[3], pole_arrays_[4], cell_start_);
    have_map_ = true;
    return Status::kOk;
  }

  Status weigh(const LocParticle* particles, int32_t m, const estimator::LocScan& scan,
               const estimator::UpdateParams& u, const estimator::LocWeighParams& w,
               float* log_lik, int32_t* matched) override {
    if (stream_ == nullptr || !have_map_) return Status::kNotInitialized;
    if (m < 0 || m > particle_capacity_) return Status::kInvalidArgument;
    if (m == 0) return Status::kOk;
    const size_t n = static_cast<size_t>(m);
    PS_CUDA_CHECK(cudaMemcpyAsync(particles_, particles, n * sizeof(LocParticle),
                                  cudaMemcpyHostToDevice, stream_));
    PS_CUDA_CHECK(
        enqueue_loc_weigh(particles_, m, scan, map_, u, w, log_lik_, matched_, stream_));
    PS_CUDA_CHECK(cudaMemcpyAsync(log_lik, log_lik_, n * sizeof(float), cudaMemcpyDeviceToHost,
                                  stream_));
    PS_CUDA_CHECK(cudaMemcpyAsync(matched, matched_, n * sizeof(int32_t), cudaMemcpyDeviceToHost,
                                  stream_));
    PS_CUDA_CHECK(cudaStreamSynchronize(stream_));
    return Status::kOk;
  }

  const char* backend_name() const override { return "cuda"; }
  const char* last_error() const override { return last_error_; }

 private:
  Status fail(int code, const char* call, const char* file, int line) {
    format_cuda_error(last_error_, sizeof last_error_, code, call, file, line);
    return Status::kBackendError;
  }

  // Frees what init() made (errors here are not actionable: the memory is gone either way).
  void release() {
    if (stream_ != nullptr) (void)cudaStreamSynchronize(stream_);
    (void)cudaFree(particles_);
    (void)cudaFree(log_lik_);
    (void)cudaFree(matched_);
    for (float*& a : pole_arrays_) {
      (void)cudaFree(a);
      a = nullptr;
    }
    (void)cudaFree(cell_start_);
    if (stream_ != nullptr) (void)cudaStreamDestroy(stream_);
    particles_ = nullptr;
    log_lik_ = nullptr;
    matched_ = nullptr;
    cell_start_ = nullptr;
    stream_ = nullptr;
    have_map_ = false;
  }

  cudaStream_t stream_ = nullptr;
  LocParticle* particles_ = nullptr;
  float* log_lik_ = nullptr;
  int32_t* matched_ = nullptr;
  float* pole_arrays_[5] = {nullptr, nullptr, nullptr, nullptr, nullptr};  // x, y, pxx, pxy, pyy
  int32_t* cell_start_ = nullptr;
  int32_t particle_capacity_ = 0;
  int32_t pole_capacity_ = 0;
  int32_t cell_capacity_ = 0;
  LocMapView map_{};
  bool have_map_ = false;
  char last_error_[256] = {};
};

}  // namespace

std::unique_ptr<estimator::LocWeigher> make_loc_weigher_cuda() {
  return std::make_unique<LocWeigherCuda>();
}

}  // namespace poleslam::cuda_backend
