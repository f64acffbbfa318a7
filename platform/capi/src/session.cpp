#include "session.hpp"

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <new>
#include <vector>

#include "backend_factory.hpp"
#include "estimator/config_table.hpp"
#include "estimator/localizer.hpp"
#include "mapio/map_file.hpp"

namespace poleslam::capi {

namespace est = poleslam::estimator;

namespace {

std::string trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  const size_t b = s.find_last_not_of(" \t\r");
  return s.substr(a, b - a + 1);
}

// One NAME=VALUE: `backend` is the C interface's own; every other name is a filter setting of
// the one table (estimator/config_table.hpp) that --param, logs and YAML use, with its checks and
// its "did you mean" for a misspelt name.
bool apply_one(const std::string& name, const std::string& value, est::FilterConfig* cfg,
               std::string* backend, std::string* error) {
  if (name == "backend") {
    if (value != "cpu" && value != "cuda") {
      *error = "backend: '" + value + "' (expected cpu or cuda)";
      return false;
    }
    *backend = value;
    return true;
  }
  est::SettingError why;
  if (est::set_setting(cfg, name.c_str(), value.c_str(), &why) != est::Status::kOk) {
    *error = why.text;
    return false;
  }
  return true;
}

}  // namespace

int apply_settings_text(const char* text, est::FilterConfig* cfg, std::string* backend,
                        std::string* error) {
  if (text == nullptr) return POLESLAM_OK;
  const std::string all(text);
  size_t from = 0;
  while (from <= all.size()) {
    const size_t sep = all.find_first_of("\n;,", from);
    const std::string item =
        trim(all.substr(from, sep == std::string::npos ? std::string::npos : sep - from));
    from = sep == std::string::npos ? all.size() + 1 : sep + 1;
    if (item.empty() || item[0] == '#') continue;
    const size_t eq = item.find('=');
    if (eq == std::string::npos) {
      *error = "config: '" + item + "': expected NAME=VALUE";
      return POLESLAM_E_CONFIG;
    }
    std::string why;
    if (!apply_one(trim(item.substr(0, eq)), trim(item.substr(eq + 1)), cfg, backend, &why)) {
      *error = "config: " + why;
      return POLESLAM_E_CONFIG;
    }
  }
  return POLESLAM_OK;
}

int Session::fail(int status, const std::string& why) const {
  error_.assign(why);
  return status;
}

int Session::from_estimator(est::Status s, const char* what) const {
  switch (s) {
    case est::Status::kOk:
      return POLESLAM_OK;
    case est::Status::kInvalidArgument:
      error_.assign(what).append(": invalid value (NaN, infinite, or out of range)");
      return POLESLAM_E_INVALID_ARGUMENT;
    case est::Status::kNotInitialized:
      error_.assign(what).append(": the filter is not initialised");
      return POLESLAM_E_INVALID_ARGUMENT;
    case est::Status::kCapacity:
      error_.assign(what).append(": capacity exceeded, extra items dropped");
      return POLESLAM_E_CAPACITY;
    case est::Status::kOutOfMemory:
      error_.assign(what).append(": out of memory");
      return POLESLAM_E_OUT_OF_MEMORY;
    case est::Status::kBackendError:
      error_.assign(what).append(": the compute backend failed");
      return POLESLAM_E_BACKEND;
  }
  return POLESLAM_E_BACKEND;
}

int Session::init(const char* config_text, const est::FilterConfig& base) {
  error_.reserve(256);
  est::FilterConfig cfg = base;
  std::string backend = "cpu";
  std::string why;
  if (apply_settings_text(config_text, &cfg, &backend, &why) != POLESLAM_OK) {
    return fail(POLESLAM_E_CONFIG, why);
  }
  est::SettingError invalid;
  if (est::validate_settings(cfg, &invalid) != est::Status::kOk) {
    return fail(POLESLAM_E_CONFIG, std::string("config: ") + invalid.text);
  }
  // The C ABI hands each input to the filter as given: the settings the runtime applies between
  // inputs and filter (platform/runtime) would be ignored here, so they are refused.
  if (cfg.geometry.gyro_turn) {
    return fail(POLESLAM_E_CONFIG,
                "config: gyro_turn is applied by the runtime (replay), not by this "
                "API: pass the gyro's rate as the twist's omega_radps instead");
  }
  if (cfg.geometry.twist_delay_s > 0.0f) {
    return fail(POLESLAM_E_CONFIG,
                "config: twist_delay_s is applied by the runtime (replay, poleslamd), not by "
                "this API: stamp each twist with the time it takes effect instead");
  }
  std::unique_ptr<est::Filter> f = bench::make_filter(backend, &why);
  if (!f) return fail(POLESLAM_E_BACKEND, "backend " + backend + ": " + why);
  const int rc = from_estimator(f->init(cfg), "init");
  if (rc != POLESLAM_OK) return rc;
  filter_ = std::move(f);
  config_ = cfg;
  backend_ = backend;
  error_.clear();
  return POLESLAM_OK;
}

int Session::reset(double x_m, double y_m, double theta_rad) {
  if (!std::isfinite(x_m) || !std::isfinite(y_m) || !std::isfinite(theta_rad)) {
    return fail(POLESLAM_E_INVALID_ARGUMENT, "reset: the pose is not finite");
  }
  est::Pose2 p;
  p.x_m = static_cast<float>(x_m);
  p.y_m = static_cast<float>(y_m);
  p.theta_rad = static_cast<float>(theta_rad);
  return from_estimator(filter_->reset(p), "reset");
}

int Session::predict_wheels(uint64_t stamp_us, double left_rad, double right_rad) {
  est::WheelInput in;
  in.stamp_us = stamp_us;
  in.left_rad = static_cast<float>(left_rad);
  in.right_rad = static_cast<float>(right_rad);
  return from_estimator(filter_->predict(in), "predict (wheels)");
}

int Session::predict_twist(uint64_t stamp_us, double v_mps, double omega_radps, double dt_s) {
  est::TwistInput in;
  in.stamp_us = stamp_us;
  in.v_mps = static_cast<float>(v_mps);
  in.omega_radps = static_cast<float>(omega_radps);
  in.dt_s = static_cast<float>(dt_s);
  return from_estimator(filter_->predict(in), "predict (twist)");
}

int Session::run_update(uint64_t stamp_us, int32_t dropped) {
  scan_.stamp_us = stamp_us;
  const int rc = from_estimator(filter_->update(scan_), "update");
  if (rc != POLESLAM_OK || dropped == 0) return rc;
  dropped_observations_ += static_cast<uint64_t>(dropped);
  return fail(POLESLAM_E_CAPACITY, "update: more observations than a scan holds; extra dropped");
}

int Session::update(uint64_t stamp_us, const poleslam_observation* obs, int32_t count) {
  if (count < 0 || (count > 0 && obs == nullptr)) {
    return fail(POLESLAM_E_INVALID_ARGUMENT, "update: count < 0, or obs NULL with count > 0");
  }
  const int32_t n = count < est::kMaxObservations ? count : est::kMaxObservations;
  scan_.count = n;
  for (int32_t i = 0; i < n; ++i) {
    scan_.obs[i].range_m = obs[i].range_m;
    scan_.obs[i].bearing_rad = obs[i].bearing_rad;
    scan_.obs[i].known_id = obs[i].known_id;
  }
  return run_update(stamp_us, count - n);
}

int Session::update_pairs(uint64_t stamp_us, const float* pairs, int32_t count, float range_scale) {
  if (count < 0 || (count > 0 && pairs == nullptr)) {
    return fail(POLESLAM_E_INVALID_ARGUMENT, "scan: nM < 0, or me NULL with nM > 0");
  }
  const int32_t n = count < est::kMaxObservations ? count : est::kMaxObservations;
  scan_.count = n;
  for (int32_t i = 0; i < n; ++i) {
    scan_.obs[i].bearing_rad = pairs[2 * i];
    scan_.obs[i].range_m = pairs[2 * i + 1] * range_scale;
    scan_.obs[i].known_id = -1;
  }
  return run_update(stamp_us, count - n);
}

int Session::get_pose(double pose[3], double cov[9], uint64_t* stamp_us) const {
  if (pose == nullptr) return fail(POLESLAM_E_INVALID_ARGUMENT, "get_pose: pose is NULL");
  const est::Estimate& e = filter_->estimate();
  pose[0] = e.pose.x_m;
  pose[1] = e.pose.y_m;
  pose[2] = e.pose.theta_rad;
  if (cov != nullptr) {
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) cov[3 * r + c] = e.cov[r][c];
    }
  }
  if (stamp_us != nullptr) *stamp_us = e.stamp_us;
  return POLESLAM_OK;
}

namespace {
void to_c(const est::SiteLandmark& l, poleslam_landmark* o) {
  *o = {l.x_m, l.y_m, l.cov_xx, l.cov_xy, l.cov_yy, l.seen_count, l.id};
}
void to_c(const est::MapLandmark& l, poleslam_landmark* o) {
  *o = {l.x_m, l.y_m, l.cov_xx, l.cov_xy, l.cov_yy, l.seen_count, l.id};
}
}  // namespace

int Session::get_map(poleslam_landmark* out, int32_t capacity, int32_t* total) const {
  if (capacity < 0 || (capacity > 0 && out == nullptr)) {
    return fail(POLESLAM_E_INVALID_ARGUMENT, "get_map: capacity < 0, or out NULL");
  }
  // The site map holds every confirmed pole; while it is empty, the best particle's map.
  const est::SiteMap& site = filter_->site_map();
  const est::Estimate& e = filter_->estimate();
  const int32_t n = site.count() > 0 ? site.count() : e.landmark_count;
  for (int32_t i = 0; i < n && i < capacity; ++i) {
    if (site.count() > 0) {
      to_c(site.at(i), &out[i]);
    } else {
      to_c(e.map[i], &out[i]);
    }
  }
  if (total != nullptr) *total = n;
  if (capacity < n) return fail(POLESLAM_E_CAPACITY, "get_map: more poles than capacity");
  return POLESLAM_OK;
}

int Session::get_stats(poleslam_stats* out) const {
  if (out == nullptr) return fail(POLESLAM_E_INVALID_ARGUMENT, "get_stats: out is NULL");
  const est::FilterStats& s = filter_->stats();
  *out = {};
  out->predictions = s.predictions;
  out->updates = s.updates;
  out->resamples = s.resamples;
  out->rejected_inputs = s.rejected_inputs;
  out->rejected_observations = s.rejected_observations;
  out->dropped_observations = dropped_observations_;
  out->map_full_drops = s.map_full_drops;
  out->neff = filter_->estimate().neff;
  int32_t total = 0;
  (void)get_map(nullptr, 0, &total);
  error_.clear();
  out->landmark_count = total;
  out->max_observations = est::kMaxObservations;
  return POLESLAM_OK;
}

int Session::save_map(const char* path) const {
  if (path == nullptr || *path == '\0') {
    return fail(POLESLAM_E_INVALID_ARGUMENT, "save_map: no path");
  }
  std::string why;
  const mapio::PoleMap m = mapio::map_from_filter(*filter_, localising_ ? "localisation" : "slam");
  if (!mapio::save_map_file(path, m, &why)) return fail(POLESLAM_E_IO, why);
  return POLESLAM_OK;
}

int Session::load_map(const char* path) {
  if (path == nullptr || *path == '\0') {
    return fail(POLESLAM_E_INVALID_ARGUMENT, "load_map: no path");
  }
  try {
    mapio::PoleMap map;
    std::string why;
    const mapio::LoadStatus ls = mapio::load_map_file(path, &map, &why);
    if (ls != mapio::LoadStatus::kOk) {
      return fail(ls == mapio::LoadStatus::kCorrupt ? POLESLAM_E_CORRUPT : POLESLAM_E_IO, why);
    }
    if (map.poles.empty()) {
      return fail(POLESLAM_E_INVALID_ARGUMENT,
                  std::string("load_map: '") + path + "' holds no pole to localise on");
    }
    // As poleslamd's start.mode localise and its "localise on the saved map" command: the
    // handle's settings, started where the filter is now (or globally, loc_global_start).
    est::FilterConfig cfg = config_;
    cfg.initial_pose = filter_->estimate().pose;
    if (static_cast<int64_t>(map.poles.size()) > cfg.localisation.map_capacity) {
      return fail(POLESLAM_E_CAPACITY, std::string("load_map: '") + path + "' holds " +
                                           std::to_string(map.poles.size()) +
                                           " poles, more than loc_map_capacity (" +
                                           std::to_string(cfg.localisation.map_capacity) + ")");
    }
    std::unique_ptr<est::Localizer> loc = bench::make_localizer(backend_, &why);
    if (!loc) return fail(POLESLAM_E_BACKEND, "load_map: backend " + backend_ + ": " + why);
    int rc = from_estimator(loc->init(cfg), "load_map: localiser init");
    if (rc != POLESLAM_OK) return rc;
    const std::vector<est::SiteLandmark> poles = mapio::site_landmarks(map);
    rc = from_estimator(loc->set_map(poles.data(), static_cast<int32_t>(poles.size())),
                        "load_map: the localiser refused the map");
    if (rc != POLESLAM_OK) return rc;
    filter_ = std::move(loc);
    localising_ = true;
    error_.clear();
    return POLESLAM_OK;
  } catch (const std::bad_alloc&) {
    return fail(POLESLAM_E_OUT_OF_MEMORY, "load_map: out of memory");
  }
}

}  // namespace poleslam::capi
