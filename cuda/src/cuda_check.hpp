// cuda/src/cuda_check.hpp: every CUDA runtime call of the backend goes through PS_CUDA_CHECK.
#pragma once

#include <cuda_runtime_api.h>

#include <cstddef>
#include <cstdio>
#include <cstring>

// On failure the calling object's fail(code, call, file, line) records the call, the CUDA error,
// file and line, and the calling function returns what fail() returns (kBackendError).
#define PS_CUDA_CHECK(call)                                                   \
  do {                                                                        \
    const cudaError_t ps_cuda_err_ = (call);                                  \
    if (ps_cuda_err_ != cudaSuccess) {                                        \
      return fail(static_cast<int>(ps_cuda_err_), #call, __FILE__, __LINE__); \
    }                                                                         \
  } while (0)

namespace poleslam::cuda_backend {

/// "<call> failed: <cuda error> (file:line)" into out[size] (the file without its directory).
inline void format_cuda_error(char* out, size_t size, int code, const char* call, const char* file,
                              int line) {
  const char* base = std::strrchr(file, '/');
  std::snprintf(out, size, "%s failed: %s (%s:%d)", call,
                cudaGetErrorString(static_cast<cudaError_t>(code)), base ? base + 1 : file, line);
}

}  // namespace poleslam::cuda_backend
