// platform/bench/backend_factory.hpp: builds a Filter for a backend name ("cpu", "cuda").
#pragma once

#include <memory>
#include <string>

#include "estimator/filter.hpp"
#include "estimator/particle_filter_cpu.hpp"
#if defined(POLESLAM_HAVE_CUDA_BACKEND)
#include "cuda_backend/particle_filter_cuda.hpp"
#endif

namespace poleslam::bench {

/// @return the filter, or nullptr with *why (unknown name, CUDA not built, no GPU present).
inline std::unique_ptr<estimator::Filter> make_filter(const std::string& backend,
                                                      std::string* why) {
  if (backend == "cpu") return std::make_unique<estimator::ParticleFilterCpu>();
  if (backend == "cuda") {
#if defined(POLESLAM_HAVE_CUDA_BACKEND)
    std::string reason;
    if (!cuda_backend::cuda_device_available(&reason)) {
      *why = "no usable CUDA device: " + reason;
      return nullptr;
    }
    return std::make_unique<cuda_backend::ParticleFilterCuda>();
#else
    *why = "this build has no CUDA backend (configure with nvcc present)";
    return nullptr;
#endif
  }
  *why = "unknown backend '" + backend + "' (cpu or cuda)";
  return nullptr;
}

}  // namespace poleslam::bench
