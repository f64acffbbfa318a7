// The settings table (config_table.hpp) and the text <-> value conversions that go with it.
#include "estimator/config_table.hpp"

#include <cerrno>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <initializer_list>
#include <limits>
#include <type_traits>

#include "estimator/capacity.hpp"

namespace poleslam::estimator {
namespace {

// A row's getter returns the field through exact<T>(): a row whose macro names the wrong type for
// its field does not compile (no silent int -> float conversion).
template <typename Want, typename Got>
constexpr Want exact(Got v) {
  static_assert(std::is_same<Want, Got>::value, "settings row: macro type does not match field");
  return v;
}

template <typename E>
constexpr int32_t enum_value(E e) {
  static_assert(std::is_enum<E>::value, "settings row: PS_ENUM on a non-enum field");
  return static_cast<int32_t>(e);
}

const EnumWord kModeWords[] = {
    {"thesis", static_cast<int32_t>(Mode::kThesis),
     "the 2013 thesis algorithm, faithful to its text (docs/thesis_mode.md)"},
    {"fastslam1", static_cast<int32_t>(Mode::kFastSlam1),
     "FastSLAM 1.0 with per-landmark EKFs (docs/fastslam1.md)"},
    {"fastslam2", static_cast<int32_t>(Mode::kFastSlam2),
     "FastSLAM 2.0: each pose drawn from the motion and the scan's observations "
     "(docs/fastslam2.md)"},
};
const EnumWord kMapFullWords[] = {
    {"drop", static_cast<int32_t>(MapFullPolicy::kDropObservation),
     "ignore the new landmark (counted in map_full_drops)"},
    {"replace_tentative", static_cast<int32_t>(MapFullPolicy::kReplaceTentative),
     "evict the weakest tentative landmark, else drop (map_full_evictions)"},
    {"replace_stale", static_cast<int32_t>(MapFullPolicy::kReplaceStale),
     "evict the weakest tentative landmark, else the confirmed one seen longest ago out of view"},
};

// Ranges: lower bound, min, upper bound, max.
#define PS_ANY Bound::kNone, 0.0, Bound::kNone, 0.0
#define PS_GT(a) Bound::kExclusive, (a), Bound::kNone, 0.0
#define PS_GE(a) Bound::kInclusive, (a), Bound::kNone, 0.0
#define PS_IN(a, b) Bound::kInclusive, (a), Bound::kInclusive, (b)         // [a, b]
#define PS_LEFT_OPEN(a, b) Bound::kExclusive, (a), Bound::kInclusive, (b)  // (a, b]

// One row per macro: NAME (a string literal), FIELD (the member path in FilterConfig), UNIT,
// RANGE (one of the PS_* ranges above) and MEANING. A row's type is checked against its field.
#define PS_INVALID(NAME) NAME ": out of its range (poleslam config lists the ranges)"
#define PS_ACCESS(FIELD, MEMBER, TYPE) \
  [](const FilterConfig& c) {          \
    SettingValue v;                    \
    v.MEMBER = exact<TYPE>(c.FIELD);   \
    return v;                          \
  },                                   \
      [](FilterConfig* c, const SettingValue& v) { c->FIELD = v.MEMBER; }
#define PS_FLOAT(NAME, FIELD, UNIT, RANGE, MEANING)                                \
  Setting {                                                                        \
    NAME, UNIT, SettingType::kFloat, RANGE, nullptr, 0, MEANING, PS_INVALID(NAME), \
        PS_ACCESS(FIELD, f, float)                                                 \
  }
#define PS_INT(NAME, FIELD, UNIT, RANGE, MEANING)                                  \
  Setting {                                                                        \
    NAME, UNIT, SettingType::kInt32, RANGE, nullptr, 0, MEANING, PS_INVALID(NAME), \
        PS_ACCESS(FIELD, i, int32_t)                                               \
  }
#define PS_UINT64(NAME, FIELD, UNIT, RANGE, MEANING)                                \
  Setting {                                                                         \
    NAME, UNIT, SettingType::kUint64, RANGE, nullptr, 0, MEANING, PS_INVALID(NAME), \
        PS_ACCESS(FIELD, u, uint64_t)                                               \
  }
#define PS_BOOL(NAME, FIELD, MEANING)                                            \
  Setting {                                                                      \
    NAME, "", SettingType::kBool, PS_ANY, nullptr, 0, MEANING, PS_INVALID(NAME), \
        PS_ACCESS(FIELD, b, bool)                                                \
  }
#define PS_ENUM(NAME, FIELD, WORDS, MEANING)                                             \
  Setting {                                                                              \
    NAME, "", SettingType::kEnum, PS_ANY, WORDS,                                         \
        static_cast<int32_t>(sizeof WORDS / sizeof WORDS[0]), MEANING, PS_INVALID(NAME), \
        [](const FilterConfig& c) {                                                      \
          SettingValue v;                                                                \
          v.i = enum_value(c.FIELD);                                                     \
          return v;                                                                      \
        },                                                                               \
        [](FilterConfig* c, const SettingValue& v) {                                     \
          c->FIELD = static_cast<decltype(c->FIELD)>(v.i);                               \
        }                                                                                \
  }

// clang-format off
const Setting kRows[] = {
  PS_ENUM("mode", mode, kModeWords, "the algorithm"),
  PS_INT("particles", particles, "", PS_IN(1, kMaxParticles), "particle count"),
  PS_UINT64("seed", seed, "", PS_ANY, "random seed (same seed and inputs: same result, bit for bit)"),
  PS_INT("threads", threads, "", PS_IN(1, 256), "CPU worker threads (results identical for any count)"),
  PS_FLOAT("initial_x_m", initial_pose.x_m, "m", PS_ANY, "initial pose, x in the map frame (replay/sim: the first truth pose)"),
  PS_FLOAT("initial_y_m", initial_pose.y_m, "m", PS_ANY, "initial pose, y in the map frame"),
  PS_FLOAT("initial_theta_rad", initial_pose.theta_rad, "rad", PS_ANY, "initial heading, CCW from the map's x axis"),
  PS_FLOAT("initial_sigma_xy_m", initial_sigma_xy_m, "m", PS_GE(0.0), "sd of the initial particle cloud in x and y"),
  PS_FLOAT("initial_sigma_theta_rad", initial_sigma_theta_rad, "rad", PS_GE(0.0), "sd of the initial particle cloud's heading"),
  PS_FLOAT("wheel_radius_m", geometry.wheel_radius_m, "m", PS_GT(0.0), "drive wheel radius"),
  PS_FLOAT("track_width_m", geometry.track_width_m, "m", PS_GT(0.0), "distance between the wheel contact points"),
  PS_FLOAT("twist_delay_s", geometry.twist_delay_s, "s", PS_IN(0.0, 1.0), "a commanded twist moves the robot this long after its stamp (drive lag; applied by the runtime)"),
  PS_BOOL("gyro_turn", geometry.gyro_turn, "the heading change comes from gyro records (a yaw-rate sensor), the distance from the odometry; the twist_* noise applies (runtime)"),
  PS_FLOAT("gyro_timeout_s", geometry.gyro_timeout_s, "s", PS_IN(0.001, 10.0), "a gyro silent this long is dead: the odometry's own turn is used (counted, warned)"),
  PS_FLOAT("gyro_bias_standstill_s", geometry.gyro_bias_standstill_s, "s", PS_IN(0.0, 3600.0), "standing still this long (no odometry motion) makes the gyro's mean rate its bias, subtracted from then on (0: never)"),
  PS_FLOAT("wheel_rw_sigma", motion.wheel_rw_sigma, "rad/sqrt(rad)", PS_GE(0.0), "wheel input: random-walk sd of each wheel's rotation per square root of a radian turned (slip)"),
  PS_FLOAT("wheel_rel_sigma", motion.wheel_rel_sigma, "1", PS_GE(0.0), "wheel input: sd of each wheel's rotation per radian turned (calibration error)"),
  PS_FLOAT("wheel_abs_sigma_rad", motion.wheel_abs_sigma_rad, "rad", PS_GE(0.0), "wheel input: additive sd of each wheel's rotation per input"),
  PS_FLOAT("twist_v_rel", motion.twist_v_rel, "1", PS_GE(0.0), "twist input: sd of v per m/s of |v|"),
  PS_FLOAT("twist_v_abs_mps", motion.twist_v_abs_mps, "m/s", PS_GE(0.0), "twist input: additive sd of v"),
  PS_FLOAT("twist_w_rel", motion.twist_w_rel, "1", PS_GE(0.0), "twist input: sd of omega per rad/s of |omega|"),
  PS_FLOAT("twist_w_per_v_rad_per_m", motion.twist_w_per_v, "rad/m", PS_GE(0.0), "twist input: sd of omega (rad/s) per m/s of |v|"),
  PS_FLOAT("twist_w_abs_radps", motion.twist_w_abs_radps, "rad/s", PS_GE(0.0), "twist input: additive sd of omega"),
  PS_BOOL("odometry_calibration", odometry.enabled, "learn the inputs' distance and rotation scale errors from the estimate and correct them"),
  PS_FLOAT("odometry_calibration_max_rel", odometry.max_rel, "1", PS_IN(0.0, 0.5), "the learnt scale factors stay within 1 +- this"),
  PS_FLOAT("odometry_calibration_window_m", odometry.window_m, "m", PS_IN(0.1, 1000.0), "travel per comparison of estimate and odometry"),
  PS_FLOAT("odometry_calibration_prior_rel", odometry.prior_rel, "1", PS_IN(0.0, 0.5), "sd of the scale errors before any travel, added to the proportional motion noise while it is learnt"),
  PS_FLOAT("mount_x_m", sensor.mount_x_m, "m", PS_IN(-100.0, 100.0), "scanner origin in the robot frame, x (forward); obs lines are measured from it"),
  PS_FLOAT("mount_y_m", sensor.mount_y_m, "m", PS_IN(-100.0, 100.0), "scanner origin in the robot frame, y (left)"),
  PS_FLOAT("mount_yaw_rad", sensor.mount_yaw_rad, "rad", PS_IN(-6.2832, 6.2832), "scanner x axis relative to the robot's x axis, CCW"),
  PS_FLOAT("sigma_range_m", sensor.sigma_range_m, "m", PS_GT(0.0), "sd of an observed pole centre's range"),
  PS_FLOAT("sigma_range_rel", sensor.sigma_range_rel, "1", PS_IN(0.0, 1.0), "sd of the range per metre of observed range, added to sigma_range_m (0: constant)"),
  PS_FLOAT("sigma_bearing_rad", sensor.sigma_bearing_rad, "rad", PS_GT(0.0), "sd of an observed pole centre's bearing"),
  PS_FLOAT("max_range_m", sensor.max_range_m, "m", PS_GT(0.0), "observations beyond are rejected, landmarks beyond not expected"),
  PS_FLOAT("min_range_m", sensor.min_range_m, "m", PS_GE(0.0), "observations nearer are rejected (< max_range_m)"),
  PS_FLOAT("fov_rad", sensor.fov_rad, "rad", PS_LEFT_OPEN(0.0, 6.2832), "full field of view, centred on the sensor's x axis"),
  PS_FLOAT("view_margin_m", sensor.view_margin_m, "m", PS_GE(0.0), "landmarks this close to the range limit are not expected (no miss counted)"),
  PS_FLOAT("view_margin_rad", sensor.view_margin_rad, "rad", PS_GE(0.0), "landmarks this close to the field's edge are not expected (no miss counted)"),
  PS_FLOAT("gate_mahalanobis2", fastslam.gate_mahalanobis2, "1", PS_GT(0.0), "squared Mahalanobis distance beyond which an observation never associates"),
  PS_FLOAT("new_landmark_mahalanobis2", fastslam.new_landmark_mahalanobis2, "1", PS_GT(0.0), "beyond this (>= gate_mahalanobis2) an unmatched observation starts a landmark"),
  PS_FLOAT("new_landmark_log_likelihood", fastslam.new_landmark_log_likelihood, "1", PS_ANY, "log weight factor charged for a new landmark"),
  PS_FLOAT("unmatched_log_likelihood", fastslam.unmatched_log_likelihood, "1", PS_ANY, "log weight factor of an observation between the two gates"),
  // confirm_seen <= 128 and tentative_max_misses <= 65535: the map-full eviction ranks tentative
  // landmarks by one packed integer of both (particle_new_slot).
  PS_FLOAT("new_landmark_margin", fastslam.new_landmark_margin, "1", PS_IN(0.0, 100.0), "> 0: new and unmatched observations are charged a match's log likelihood at the new-landmark gate with their own noise, less this (0: the constants)"),
  PS_INT("confirm_seen", fastslam.confirm_seen, "sightings", PS_IN(1, 128), "sightings that confirm a landmark (reported, kept longer)"),
  PS_INT("tentative_max_misses", fastslam.tentative_max_misses, "scans", PS_IN(1, 65535), "a tentative landmark expected but missed this often is removed"),
  PS_INT("confirmed_max_misses", fastslam.confirmed_max_misses, "scans", PS_IN(1, 2147483647), "a confirmed landmark missed this many scans in a row is removed"),
  PS_FLOAT("resample_neff_ratio", fastslam.resample_neff_ratio, "1", PS_IN(0.0, 1.0), "resample when Neff < ratio * particles"),
  PS_FLOAT("same_pole_m", fastslam.same_pole_m, "m", PS_IN(0.0, 10.0), "poles stand at least this far apart: an observation this close to a confirmed landmark is that landmark, and none is mapped this close to any (0: gates only)"),
  PS_FLOAT("noise_adapt_scans", fastslam.noise_adapt_scans, "scans", PS_IN(0.0, 1.0e6), "time constant of the measurement-noise adaptation (0: off)"),
  PS_FLOAT("noise_adapt_max_scale", fastslam.noise_adapt_max_scale, "1", PS_IN(1.0, 100.0), "largest factor the adaptation may raise sigma_range_m and sigma_bearing_rad by"),
  PS_ENUM("map_full_policy", map_full, kMapFullWords, "what a particle does with a new landmark when all its slots are taken"),
  PS_INT("site_capacity", site.capacity, "poles", PS_IN(0, 1 << 20), "poles the site map holds (every confirmed pole; 0: off, no recall)"),
  PS_FLOAT("site_recall_margin_m", site.recall_margin_m, "m", PS_IN(0.0, 100.0), "archived poles within max_range_m + this of the scanner are offered back to the particles"),
  PS_INT("loc_map_capacity", localisation.map_capacity, "poles", PS_IN(1, 1 << 20), "localisation: poles the shared map can hold"),
  PS_FLOAT("loc_outlier_log_likelihood", localisation.outlier_log_likelihood, "1", PS_IN(-100.0, 0.0), "localisation: log likelihood of an observation that matches no map pole (the floor: clutter never kills a particle)"),
  PS_BOOL("loc_global_start", localisation.global_start, "localisation: start unknown (particles uniform over the map's box, every heading) instead of at initial_*"),
  PS_FLOAT("loc_global_margin_m", localisation.global_margin_m, "m", PS_IN(0.0, 1000.0), "localisation: the global start's box is the map's bounding box plus this"),
  PS_FLOAT("loc_converged_sigma_xy_m", localisation.converged_sigma_xy_m, "m", PS_GT(0.0), "localisation: converged when the cloud's sd in x and y are below this ..."),
  PS_FLOAT("loc_converged_sigma_theta_rad", localisation.converged_sigma_theta_rad, "rad", PS_GT(0.0), "... and its heading sd below this"),
  PS_FLOAT("loc_anneal_max_m", localisation.anneal_max_m, "m", PS_IN(0.0, 10.0), "localisation: while not converged, observations are widened by the cloud's spread up to this (0: never)"),
  PS_INT("loc_relocalise_after_scans", localisation.relocalise_after_scans, "scans", PS_IN(0, 2147483647), "localisation: a global start that converged, then explains under half the observations this many scans in a row, starts over (0: never)"),
  PS_FLOAT("thesis_gate_m", thesis.association_gate_m, "m", PS_GT(0.0), "Euclidean distance for 'same landmark'"),
  PS_FLOAT("thesis_sigma_bearing_rad", thesis.weight_sigma_bearing_rad, "rad", PS_GT(0.0), "bearing sd of the weight function"),
  PS_FLOAT("thesis_sigma_range_m", thesis.weight_sigma_range_m, "m", PS_GT(0.0), "range sd of the weight function"),
  PS_INT("thesis_prune_min_seen", thesis.prune_min_seen, "sightings", PS_IN(0, 2147483647), "landmarks seen fewer times than this ..."),
  PS_INT("thesis_prune_after_scans", thesis.prune_after_steps, "scans", PS_IN(0, 2147483647), "... and unseen this many scans are removed"),
  PS_FLOAT("track_gate_mahalanobis2", track.gate_mahalanobis2, "1", PS_GT(0.0), "track monitor: an observation within this squared Mahalanobis distance of a confirmed landmark (observation, landmark and pose covariance together) is explained"),
  PS_FLOAT("track_window_observations", track.window_observations, "observations", PS_IN(1.0, 1.0e6), "track monitor: time constant of the explained fraction's moving average"),
  PS_FLOAT("track_degraded_below", track.degraded_below, "1", PS_IN(0.0, 1.0), "track monitor: the track is degraded while the explained fraction is below this (0: never)"),
};
// clang-format on

#undef PS_ENUM
#undef PS_BOOL
#undef PS_UINT64
#undef PS_INT
#undef PS_FLOAT
#undef PS_ACCESS
#undef PS_INVALID
#undef PS_LEFT_OPEN
#undef PS_IN
#undef PS_GE
#undef PS_GT
#undef PS_ANY

constexpr int32_t kRowCount = static_cast<int32_t>(sizeof kRows / sizeof kRows[0]);

// The first row of each group (rows keep the order of FilterConfig's members; a row added inside
// a group needs nothing here).
struct Group {
  const char* first_row;
  const char* heading;
};
const Group kGroups[] = {
    {"mode", "The run"},
    {"initial_x_m", "Start"},
    {"wheel_radius_m", "Robot geometry"},
    {"wheel_rw_sigma", "Motion noise"},
    {"odometry_calibration", "Odometry calibration"},
    {"mount_x_m", "Sensor model"},
    {"gate_mahalanobis2", "FastSLAM 1.0"},
    {"site_capacity", "Site map"},
    {"loc_map_capacity", "Localisation on a saved map"},
    {"thesis_gate_m", "Thesis mode"},
    {"track_gate_mahalanobis2", "Track monitor"},
};

void say(SettingError* why, const char* fmt, ...) __attribute__((format(printf, 2, 3)));
void say(SettingError* why, const char* fmt, ...) {
  if (why == nullptr) return;
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(why->text, sizeof why->text, fmt, ap);
  va_end(ap);
}

/// Copies `text` without surrounding blanks into buf. false when it does not fit.
bool trimmed(const char* text, char* buf, size_t size) {
  const char* a = text;
  while (*a == ' ' || *a == '\t') ++a;
  size_t n = std::strlen(a);
  while (n > 0 && (a[n - 1] == ' ' || a[n - 1] == '\t' || a[n - 1] == '\r' || a[n - 1] == '\n'))
    --n;
  if (n >= size) return false;
  std::memcpy(buf, a, n);
  buf[n] = '\0';
  return true;
}

bool in_range(const Setting& s, double v) {
  if (s.lower == Bound::kInclusive && !(v >= s.min)) return false;
  if (s.lower == Bound::kExclusive && !(v > s.min)) return false;
  if (s.upper == Bound::kInclusive && !(v <= s.max)) return false;
  if (s.upper == Bound::kExclusive && !(v < s.max)) return false;
  return true;
}

Status out_of_range(const Setting& s, const SettingValue& v, SettingError* why) {
  char value[48];
  char range[64];
  format_setting_value(s, v, value, sizeof value);
  format_setting_range(s, range, sizeof range);
  say(why, "%s: %s%s%s is out of range, valid: %s%s%s", s.name, value, *s.unit ? " " : "", s.unit,
      range, *s.unit ? " " : "", s.unit);
  return Status::kInvalidArgument;
}

// Levenshtein distance, bounded by the buffer (names are short; longer input is no misspelling).
constexpr size_t kMaxNameForSuggestion = 64;
int32_t edit_distance(const char* a, size_t na, const char* b) {
  const size_t nb = std::strlen(b);
  if (na > kMaxNameForSuggestion || nb > kMaxNameForSuggestion) return 1 << 20;
  int32_t prev[kMaxNameForSuggestion + 1];
  int32_t cur[kMaxNameForSuggestion + 1];
  for (size_t j = 0; j <= nb; ++j) prev[j] = static_cast<int32_t>(j);
  for (size_t i = 1; i <= na; ++i) {
    cur[0] = static_cast<int32_t>(i);
    for (size_t j = 1; j <= nb; ++j) {
      const int32_t sub = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      const int32_t del = prev[j] + 1;
      const int32_t ins = cur[j - 1] + 1;
      cur[j] = sub < del ? (sub < ins ? sub : ins) : (del < ins ? del : ins);
    }
    std::memcpy(prev, cur, sizeof(int32_t) * (nb + 1));
  }
  return prev[nb];
}

/// `a` (length na) is a subsequence of `b`: "track_m" in "track_width_m".
bool subsequence(const char* a, size_t na, const char* b) {
  size_t i = 0;
  for (const char* p = b; *p != '\0' && i < na; ++p) {
    if (*p == a[i]) ++i;
  }
  return i == na;
}

}  // namespace

const Setting* settings_begin() {
  return kRows;
}
const Setting* settings_end() {
  return kRows + kRowCount;
}
int32_t setting_count() {
  return kRowCount;
}

const Setting* find_setting(const char* name) {
  if (name == nullptr) return nullptr;
  for (const Setting& s : kRows) {
    if (std::strcmp(s.name, name) == 0) return &s;
  }
  return nullptr;
}

const Setting* nearest_setting(const char* name) {
  if (name == nullptr) return nullptr;
  // Also try what follows the last '.' or ':' (older documents wrote "sensor.sigma_range_m").
  const char* tail = name;
  for (const char* p = name; *p != '\0'; ++p) {
    if (*p == '.' || *p == ':') tail = p + 1;
  }
  const Setting* best = nullptr;
  int32_t best_d = 1 << 20;
  for (const char* q : {name, tail}) {
    const size_t n = std::strlen(q);
    if (n < 2) continue;
    const int32_t plausible = n / 3 > 2 ? static_cast<int32_t>(n / 3) : 2;
    for (const Setting& s : kRows) {
      const int32_t d = edit_distance(q, n, s.name);
      if (d > plausible && !(n >= 4 && subsequence(q, n, s.name))) continue;
      if (d < best_d) {
        best_d = d;
        best = &s;
      }
    }
  }
  return best;
}

const char* setting_group_heading(const Setting& s) {
  for (const Group& g : kGroups) {
    if (std::strcmp(g.first_row, s.name) == 0) return g.heading;
  }
  return nullptr;
}

SettingValue setting_default(const Setting& s) {
  return s.get(FilterConfig{});
}

Status check_setting(const Setting& s, const SettingValue& v, SettingError* why) {
  switch (s.type) {
    case SettingType::kFloat:
      if (!std::isfinite(v.f)) {
        say(why, "%s: not a finite number", s.name);
        return Status::kInvalidArgument;
      }
      return in_range(s, static_cast<double>(v.f)) ? Status::kOk : out_of_range(s, v, why);
    case SettingType::kInt32:
      return in_range(s, static_cast<double>(v.i)) ? Status::kOk : out_of_range(s, v, why);
    case SettingType::kUint64:
      return in_range(s, static_cast<double>(v.u)) ? Status::kOk : out_of_range(s, v, why);
    case SettingType::kBool:
      return Status::kOk;
    case SettingType::kEnum:
      for (int32_t k = 0; k < s.word_count; ++k) {
        if (s.words[k].value == v.i) return Status::kOk;
      }
      return out_of_range(s, v, why);
  }
  say(why, "%s: unknown setting type", s.name);
  return Status::kInvalidArgument;
}

Status parse_setting(const Setting& s, const char* text, SettingValue* out, SettingError* why) {
  char buf[80];
  if (text == nullptr || !trimmed(text, buf, sizeof buf)) {
    say(why, "%s: value too long", s.name);
    return Status::kInvalidArgument;
  }
  if (buf[0] == '\0') {
    say(why, "%s: empty value", s.name);
    return Status::kInvalidArgument;
  }
  SettingValue v;
  char* end = nullptr;
  errno = 0;
  switch (s.type) {
    case SettingType::kFloat: {
      const double d = std::strtod(buf, &end);
      if (end == buf || *end != '\0') {
        say(why, "%s: '%s' is not a number", s.name, buf);
        return Status::kInvalidArgument;
      }
      if (!std::isfinite(d)) {
        say(why, "%s: '%s' is not a finite number", s.name, buf);
        return Status::kInvalidArgument;
      }
      v.f = static_cast<float>(d);
      if (!std::isfinite(v.f)) {
        say(why, "%s: '%s' does not fit a float", s.name, buf);
        return Status::kInvalidArgument;
      }
      break;
    }
    case SettingType::kInt32: {
      const long long n = std::strtoll(buf, &end, 10);
      if (end == buf || *end != '\0') {
        say(why, "%s: '%s' is not an integer", s.name, buf);
        return Status::kInvalidArgument;
      }
      if (errno == ERANGE || n < std::numeric_limits<int32_t>::min() ||
          n > std::numeric_limits<int32_t>::max()) {
        char range[64];
        format_setting_range(s, range, sizeof range);
        say(why, "%s: %s is out of range, valid: %s", s.name, buf, range);
        return Status::kInvalidArgument;
      }
      v.i = static_cast<int32_t>(n);
      break;
    }
    case SettingType::kUint64: {
      // strtoull would accept "-1" and wrap it.
      const bool digits_only = buf[0] >= '0' && buf[0] <= '9';
      const unsigned long long n = std::strtoull(buf, &end, 10);
      if (!digits_only || end == buf || *end != '\0') {
        say(why, "%s: '%s' is not an unsigned integer", s.name, buf);
        return Status::kInvalidArgument;
      }
      if (errno == ERANGE) {
        say(why, "%s: %s is out of range, valid: [0, 2^64-1]", s.name, buf);
        return Status::kInvalidArgument;
      }
      v.u = static_cast<uint64_t>(n);
      break;
    }
    case SettingType::kBool:
      if (std::strcmp(buf, "true") == 0) {
        v.b = true;
      } else if (std::strcmp(buf, "false") == 0) {
        v.b = false;
      } else {
        say(why, "%s: '%s' is not true or false", s.name, buf);
        return Status::kInvalidArgument;
      }
      break;
    case SettingType::kEnum: {
      int32_t k = 0;
      while (k < s.word_count && std::strcmp(buf, s.words[k].word) != 0) ++k;
      if (k == s.word_count) {
        char range[64];
        format_setting_range(s, range, sizeof range);
        say(why, "%s: '%s' is not one of %s", s.name, buf, range);
        return Status::kInvalidArgument;
      }
      v.i = s.words[k].value;
      break;
    }
  }
  if (check_setting(s, v, why) != Status::kOk) return Status::kInvalidArgument;
  *out = v;
  return Status::kOk;
}

void describe_unknown_setting(const char* name, SettingError* why) {
  const Setting* near = nearest_setting(name);
  if (near != nullptr) {
    say(why, "unknown setting '%s' (did you mean '%s'?)", name ? name : "", near->name);
  } else {
    say(why, "unknown setting '%s' (poleslam config lists them)", name ? name : "");
  }
}

Status set_setting(FilterConfig* config, const char* name, const char* text, SettingError* why) {
  const Setting* s = find_setting(name);
  if (s == nullptr) {
    describe_unknown_setting(name, why);
    return Status::kInvalidArgument;
  }
  SettingValue v;
  if (parse_setting(*s, text, &v, why) != Status::kOk) return Status::kInvalidArgument;
  s->set(config, v);
  return Status::kOk;
}

int32_t format_setting_value(const Setting& s, const SettingValue& v, char* buf, int32_t size) {
  const size_t n = size > 0 ? static_cast<size_t>(size) : 0;
  switch (s.type) {
    case SettingType::kFloat: {
      // The shortest decimal that reads back to the same float, without an exponent where a
      // person would not write one ("30", not "3e+01"; "1e-06" stays).
      const double a = std::fabs(static_cast<double>(v.f));
      const bool plain = a >= 1e-4 && a < 1e9;
      int len = 0;
      for (int p = 1; p <= 9; ++p) {
        char tmp[48];
        len = std::snprintf(tmp, sizeof tmp, "%.*g", p, static_cast<double>(v.f));
        const bool exact = std::strtof(tmp, nullptr) == v.f;
        const bool readable = !plain || std::strchr(tmp, 'e') == nullptr;
        if ((exact && readable) || p == 9 || !std::isfinite(v.f)) {
          return std::snprintf(buf, n, "%s", tmp);
        }
      }
      return len;
    }
    case SettingType::kInt32:
      return std::snprintf(buf, n, "%d", static_cast<int>(v.i));
    case SettingType::kUint64:
      return std::snprintf(buf, n, "%llu", static_cast<unsigned long long>(v.u));
    case SettingType::kBool:
      return std::snprintf(buf, n, "%s", v.b ? "true" : "false");
    case SettingType::kEnum:
      for (int32_t k = 0; k < s.word_count; ++k) {
        if (s.words[k].value == v.i) return std::snprintf(buf, n, "%s", s.words[k].word);
      }
      return std::snprintf(buf, n, "%d", static_cast<int>(v.i));
  }
  return std::snprintf(buf, n, "?");
}

int32_t format_setting_range(const Setting& s, char* buf, int32_t size) {
  const size_t n = size > 0 ? static_cast<size_t>(size) : 0;
  if (s.type == SettingType::kBool) return std::snprintf(buf, n, "true | false");
  if (s.type == SettingType::kEnum) {
    int32_t len = 0;
    if (n > 0) buf[0] = '\0';
    for (int32_t k = 0; k < s.word_count; ++k) {
      const size_t at = static_cast<size_t>(len) < n ? static_cast<size_t>(len) : n;
      len += std::snprintf(buf + at, n - at, "%s%s", k ? " | " : "", s.words[k].word);
    }
    return len;
  }
  char lo[32];
  char hi[32];
  if (s.lower == Bound::kNone) {
    std::snprintf(lo, sizeof lo, "(-inf");
  } else {
    std::snprintf(lo, sizeof lo, "%s%.10g", s.lower == Bound::kInclusive ? "[" : "(", s.min);
  }
  if (s.upper == Bound::kNone) {
    std::snprintf(hi, sizeof hi, "+inf)");
  } else {
    std::snprintf(hi, sizeof hi, "%.10g%s", s.max, s.upper == Bound::kInclusive ? "]" : ")");
  }
  // A uint64 without bounds is the type's whole range.
  if (s.type == SettingType::kUint64 && s.lower == Bound::kNone && s.upper == Bound::kNone)
    return std::snprintf(buf, n, "[0, 2^64-1]");
  return std::snprintf(buf, n, "%s, %s", lo, hi);
}

const Setting* first_invalid_setting(const FilterConfig& config) {
  for (const Setting& s : kRows) {
    if (check_setting(s, s.get(config), nullptr) != Status::kOk) return &s;
  }
  return nullptr;
}

Status validate_settings(const FilterConfig& config, SettingError* why) {
  for (const Setting& s : kRows) {
    if (check_setting(s, s.get(config), why) != Status::kOk) return Status::kInvalidArgument;
  }
  const char* rule = nullptr;
  if (validate(config, &rule) != Status::kOk) {
    say(why, "%s", rule ? rule : "invalid configuration");
    return Status::kInvalidArgument;
  }
  return Status::kOk;
}

}  // namespace poleslam::estimator

static_assert(std::numeric_limits<float>::is_iec559, "settings: floats must be IEEE 754");
