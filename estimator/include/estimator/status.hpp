// estimator/status.hpp: outcomes of estimator calls. No exceptions anywhere in estimator/.
#pragma once

#include <cstdint>

namespace poleslam::estimator {

enum class Status : int32_t {
  kOk = 0,
  kInvalidArgument,  ///< NaN/Inf input, negative dt, bad config value
  kNotInitialized,   ///< step called before init()
  kCapacity,         ///< more items than the compile-time capacity (extra items dropped)
  kOutOfMemory,      ///< init() could not allocate
  kBackendError,     ///< the compute backend failed (CUDA error, thread start failure)
};

constexpr const char* to_string(Status s) {
  switch (s) {
    case Status::kOk:
      return "ok";
    case Status::kInvalidArgument:
      return "invalid_argument";
    case Status::kNotInitialized:
      return "not_initialized";
    case Status::kCapacity:
      return "capacity";
    case Status::kOutOfMemory:
      return "out_of_memory";
    case Status::kBackendError:
      return "backend_error";
  }
  return "unknown";
}

}  // namespace poleslam::estimator
