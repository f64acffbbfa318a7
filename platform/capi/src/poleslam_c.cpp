// libpoleslam.so: the handle-based C interface (poleslam/poleslam.h) over capi::Session.
// No exception leaves a function: each body that can allocate is wrapped (std::bad_alloc ->
// POLESLAM_E_OUT_OF_MEMORY).
#include <cstring>
#include <new>
#include <string>

#include "mapio/map_file.hpp"
#include "poleslam/poleslam.h"
#include "session.hpp"

struct poleslam_filter {
  poleslam::capi::Session session;
};

namespace {

void copy_error(const std::string& why, char* error, int32_t error_size) {
  if (error == nullptr || error_size <= 0) return;
  const size_t n = why.size() < static_cast<size_t>(error_size - 1)
                       ? why.size()
                       : static_cast<size_t>(error_size - 1);
  std::memcpy(error, why.data(), n);
  error[n] = '\0';
}

// Runs fn() on a ready handle; NULL or failed handles get POLESLAM_E_INVALID_ARGUMENT.
template <typename Handle, typename Fn>
int with(Handle* h, Fn fn) {
  if (h == nullptr || !h->session.ready()) return POLESLAM_E_INVALID_ARGUMENT;
  try {
    h->session.clear_error();
    return fn(h->session);
  } catch (const std::bad_alloc&) {
    return h->session.fail(POLESLAM_E_OUT_OF_MEMORY, "out of memory");
  } catch (...) {
    return h->session.fail(POLESLAM_E_BACKEND, "internal error");
  }
}

}  // namespace

extern "C" {

POLESLAM_API int poleslam_api_version(void) {
  return POLESLAM_API_VERSION;
}

POLESLAM_API const char* poleslam_status_name(int status) {
  switch (status) {
    case POLESLAM_OK:
      return "ok";
    case POLESLAM_E_INVALID_ARGUMENT:
      return "invalid_argument";
    case POLESLAM_E_CONFIG:
      return "config";
    case POLESLAM_E_OUT_OF_MEMORY:
      return "out_of_memory";
    case POLESLAM_E_BACKEND:
      return "backend";
    case POLESLAM_E_CAPACITY:
      return "capacity";
    case POLESLAM_E_IO:
      return "io";
    case POLESLAM_E_CORRUPT:
      return "corrupt";
    case POLESLAM_E_UNSUPPORTED:
      return "unsupported";
    default:
      return "unknown";
  }
}

POLESLAM_API int poleslam_create(const char* config, poleslam_filter** out, char* error,
                                 int32_t error_size) {
  if (out == nullptr) {
    copy_error("poleslam_create: out is NULL", error, error_size);
    return POLESLAM_E_INVALID_ARGUMENT;
  }
  *out = nullptr;
  try {
    poleslam_filter* h = new poleslam_filter;
    const int rc = h->session.init(config, poleslam::estimator::FilterConfig{});
    if (rc != POLESLAM_OK) {
      copy_error(h->session.error(), error, error_size);
      delete h;
      return rc;
    }
    copy_error("", error, error_size);
    *out = h;
    return POLESLAM_OK;
  } catch (const std::bad_alloc&) {
    copy_error("poleslam_create: out of memory", error, error_size);
    return POLESLAM_E_OUT_OF_MEMORY;
  } catch (...) {
    copy_error("poleslam_create: internal error", error, error_size);
    return POLESLAM_E_BACKEND;
  }
}

POLESLAM_API void poleslam_destroy(poleslam_filter* handle) {
  delete handle;
}

POLESLAM_API const char* poleslam_last_error(const poleslam_filter* handle) {
  return handle == nullptr ? "NULL handle" : handle->session.error();
}

POLESLAM_API int poleslam_reset(poleslam_filter* h, double x_m, double y_m, double theta_rad) {
  return with(h, [&](auto& s) { return s.reset(x_m, y_m, theta_rad); });
}

POLESLAM_API int poleslam_predict_wheels(poleslam_filter* h, uint64_t stamp_us, double left_rad,
                                         double right_rad) {
  return with(h, [&](auto& s) { return s.predict_wheels(stamp_us, left_rad, right_rad); });
}

POLESLAM_API int poleslam_predict_twist(poleslam_filter* h, uint64_t stamp_us, double v_mps,
                                        double omega_radps, double dt_s) {
  return with(h, [&](auto& s) { return s.predict_twist(stamp_us, v_mps, omega_radps, dt_s); });
}

POLESLAM_API int poleslam_update(poleslam_filter* h, uint64_t stamp_us,
                                 const poleslam_observation* obs, int32_t count) {
  return with(h, [&](auto& s) { return s.update(stamp_us, obs, count); });
}

POLESLAM_API int poleslam_step_wheels(poleslam_filter* h, uint64_t stamp_us, double left_rad,
                                      double right_rad, const poleslam_observation* obs,
                                      int32_t count) {
  return with(h, [&](auto& s) {
    if (obs == nullptr && count != 0) {
      return s.fail(POLESLAM_E_INVALID_ARGUMENT, "step: obs NULL with count != 0");
    }
    const int rc = s.predict_wheels(stamp_us, left_rad, right_rad);
    if (rc != POLESLAM_OK || obs == nullptr) return rc;
    return s.update(stamp_us, obs, count);
  });
}

POLESLAM_API int poleslam_step_twist(poleslam_filter* h, uint64_t stamp_us, double v_mps,
                                     double omega_radps, double dt_s,
                                     const poleslam_observation* obs, int32_t count) {
  return with(h, [&](auto& s) {
    if (obs == nullptr && count != 0) {
      return s.fail(POLESLAM_E_INVALID_ARGUMENT, "step: obs NULL with count != 0");
    }
    const int rc = s.predict_twist(stamp_us, v_mps, omega_radps, dt_s);
    if (rc != POLESLAM_OK || obs == nullptr) return rc;
    return s.update(stamp_us, obs, count);
  });
}

POLESLAM_API int poleslam_get_pose(const poleslam_filter* h, double pose[3], double cov[9],
                                   uint64_t* stamp_us) {
  return with(h, [&](const auto& s) { return s.get_pose(pose, cov, stamp_us); });
}

POLESLAM_API int poleslam_get_map(const poleslam_filter* h, poleslam_landmark* out,
                                  int32_t capacity, int32_t* total) {
  return with(h, [&](const auto& s) { return s.get_map(out, capacity, total); });
}

POLESLAM_API int poleslam_get_stats(const poleslam_filter* h, poleslam_stats* out) {
  return with(h, [&](const auto& s) { return s.get_stats(out); });
}

POLESLAM_API int poleslam_save_map(const poleslam_filter* h, const char* path) {
  return with(h, [&](const auto& s) { return s.save_map(path); });
}

POLESLAM_API int poleslam_load_map(poleslam_filter* h, const char* path) {
  return with(h, [&](auto& s) { return s.load_map(path); });
}

POLESLAM_API int poleslam_read_map_file(const char* path, poleslam_landmark* out, int32_t capacity,
                                        int32_t* total, char* error, int32_t error_size) {
  if (path == nullptr || capacity < 0 || (capacity > 0 && out == nullptr)) {
    copy_error("poleslam_read_map_file: path NULL, capacity < 0 or out NULL", error, error_size);
    return POLESLAM_E_INVALID_ARGUMENT;
  }
  try {
    poleslam::mapio::PoleMap map;
    std::string why;
    const poleslam::mapio::LoadStatus ls = poleslam::mapio::load_map_file(path, &map, &why);
    if (ls != poleslam::mapio::LoadStatus::kOk) {
      copy_error(why, error, error_size);
      return ls == poleslam::mapio::LoadStatus::kCorrupt ? POLESLAM_E_CORRUPT : POLESLAM_E_IO;
    }
    const int32_t n = static_cast<int32_t>(map.poles.size());
    for (int32_t i = 0; i < n && i < capacity; ++i) {
      const poleslam::mapio::MapPole& p = map.poles[static_cast<size_t>(i)];
      out[i] = {p.x_m, p.y_m, p.cov_xx_m2, p.cov_xy_m2, p.cov_yy_m2, p.seen_count, p.id};
    }
    if (total != nullptr) *total = n;
    copy_error(capacity < n ? "poleslam_read_map_file: more poles than capacity" : "", error,
               error_size);
    return capacity < n ? POLESLAM_E_CAPACITY : POLESLAM_OK;
  } catch (const std::bad_alloc&) {
    copy_error("poleslam_read_map_file: out of memory", error, error_size);
    return POLESLAM_E_OUT_OF_MEMORY;
  }
}

}  // extern "C"
