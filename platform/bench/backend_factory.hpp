// platform/bench/backend_factory.hpp: builds a Filter for a backend name ("cpu", "cuda").
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "estimator/filter.hpp"
#include "estimator/localizer.hpp"
#include "estimator/particle_filter_cpu.hpp"
#if defined(POLESLAM_HAVE_CUDA_BACKEND)
#include "cuda_backend/loc_weigher_cuda.hpp"
#include "cuda_backend/particle_filter_cuda.hpp"
#endif

namespace poleslam::bench {

/// Parses "auto", "baseline" or "avx2". @return false for anything else.
inline bool parse_cpu_isa(const std::string& text, estimator::CpuIsa* out) {
  for (estimator::CpuIsa isa :
       {estimator::CpuIsa::kAuto, estimator::CpuIsa::kBaseline, estimator::CpuIsa::kAvx2}) {
    if (text == estimator::to_string(isa)) {
      *out = isa;
      return true;
    }
  }
  return false;
}

/// Whether the CUDA backend can run here: built in, and a usable device. Otherwise false with *why.
inline bool cuda_ready(std::string* why) {
#if defined(POLESLAM_HAVE_CUDA_BACKEND)
  std::string reason;
  if (cuda_backend::cuda_device_available(&reason)) return true;
  *why = "no usable CUDA device: " + reason;
#else
  *why = "this build has no CUDA backend (configure with nvcc present)";
#endif
  return false;
}

/// @return the filter, or nullptr with *why (unknown name, CUDA not built, no GPU present, CPU
/// instruction set not available here). `isa` applies to the CPU backend.
inline std::unique_ptr<estimator::Filter> make_filter(
    const std::string& backend, std::string* why,
    estimator::CpuIsa isa = estimator::CpuIsa::kAuto) {
  if (backend == "cpu") {
    if (!estimator::cpu_isa_available(isa)) {
      *why = std::string("CPU instruction set '") + estimator::to_string(isa) +
             "' is not available on this host or build";
      return nullptr;
    }
    return std::make_unique<estimator::ParticleFilterCpu>(isa);
  }
  if (backend == "cuda") {
    if (!cuda_ready(why)) return nullptr;
#if defined(POLESLAM_HAVE_CUDA_BACKEND)
    return std::make_unique<cuda_backend::ParticleFilterCuda>();
#endif
  }
  *why = "unknown backend '" + backend + "' (cpu or cuda)";
  return nullptr;
}

/// A localiser on a fixed map (estimator::Localizer) for `backend`: "cpu" weighs its particles
/// on the CPU worker pool, "cuda" on the GPU (estimator/loc_weigher.hpp; the same results).
/// @return the localiser (not initialised), or nullptr with *why as make_filter says.
inline std::unique_ptr<estimator::Localizer> make_localizer(const std::string& backend,
                                                            std::string* why) {
  if (backend == "cpu") return std::make_unique<estimator::Localizer>();
  if (backend == "cuda") {
    if (!cuda_ready(why)) return nullptr;
#if defined(POLESLAM_HAVE_CUDA_BACKEND)
    return std::make_unique<estimator::Localizer>(cuda_backend::make_loc_weigher_cuda());
#endif
  }
  *why = "unknown backend '" + backend + "' (cpu or cuda)";
  return nullptr;
}

/// The instruction set a CPU filter's update runs with (after init), "-" for other backends.
inline const char* filter_cpu_isa(const estimator::Filter& f) {
  const auto* cpu = dynamic_cast<const estimator::ParticleFilterCpu*>(&f);
  return cpu != nullptr ? estimator::to_string(cpu->cpu_isa()) : "-";
}

/// Why init() of `f` failed: the status and, for the CUDA backend, its last error.
inline std::string init_failure(const estimator::Filter& f, estimator::Status st) {
  std::string why =
      std::string(f.backend_name()) + " filter init failed: " + estimator::to_string(st);
#if defined(POLESLAM_HAVE_CUDA_BACKEND)
  const auto* gpu = dynamic_cast<const cuda_backend::ParticleFilterCuda*>(&f);
  if (gpu != nullptr && gpu->last_error()[0] != '\0')
    why += std::string(" (") + gpu->last_error() + ")";
#endif
  const auto* loc = dynamic_cast<const estimator::Localizer*>(&f);
  if (loc != nullptr && loc->weigher_error()[0] != '\0')
    why += std::string(" (") + loc->weigher_error() + ")";
  return why;
}

/// make_localizer, then init(cfg) and set_map(poles): a localiser ready to step, or nullptr with
/// *why ("localiser: <init failure>" or "the localiser refused the map (...)").
inline std::unique_ptr<estimator::Localizer> start_localizer(
    const std::string& backend, const estimator::FilterConfig& cfg,
    const std::vector<estimator::SiteLandmark>& poles, std::string* why) {
  std::unique_ptr<estimator::Localizer> loc = make_localizer(backend, why);
  if (!loc) return nullptr;
  estimator::Status st = loc->init(cfg);
  if (st != estimator::Status::kOk) {
    *why = "localiser: " + init_failure(*loc, st);
    return nullptr;
  }
  st = loc->set_map(poles.data(), static_cast<int32_t>(poles.size()));
  if (st != estimator::Status::kOk) {
    *why = std::string("the localiser refused the map (") + estimator::to_string(st) +
           "; a pole's values out of float range?)";
    return nullptr;
  }
  return loc;
}

}  // namespace poleslam::bench
