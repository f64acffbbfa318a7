/* poleslam/poleslam.h: the C interface of PoleSLAM (libpoleslam.so), for new code and for
 * LabVIEW's Call Library Function Node. C99, no C++ types; every function has C linkage.
 *
 * Model: a handle owns one filter. Create it from a configuration, feed it motion (wheel rotation
 * increments or a body twist) and scans (the poles one LIDAR revolution saw), read the pose, its
 * covariance and the map, save the map, load a saved map to localise on, destroy it.
 *
 * Units: SI everywhere: metres, radians, seconds; time stamps in microseconds of the caller's
 * monotonic clock (they are carried into the estimate, never compared with a wall clock).
 * Frames: world W (the map); robot R (x forward, y left, origin at the drive axle centre);
 * scanner S, mounted at (mount_x_m, mount_y_m, mount_yaw_rad) in R. Observations are measured
 * from the scanner: range from its origin, bearing from its x axis, counter-clockwise positive.
 *
 * Errors: every function returns an int status (POLESLAM_OK = 0, negative on failure);
 * poleslam_last_error(handle) tells what went wrong in words. Bad input (NaN, a negative dt, an
 * observation out of the sensor's range) is refused and counted, never crashes the library or
 * corrupts the estimate. No exceptions cross this interface; nothing is printed.
 *
 * Memory: poleslam_create() allocates everything the filter needs; steps allocate nothing.
 * Threading: no globals. A handle is used by one thread at a time (calls on one handle must not
 * overlap); different handles may be used from different threads at once. The filter may use
 * worker threads of its own (setting `threads`), invisible to the caller.
 */
#ifndef POLESLAM_POLESLAM_H
#define POLESLAM_POLESLAM_H

#include <stdint.h>

#if defined(_WIN32)
#define POLESLAM_API __declspec(dllexport)
#else
#define POLESLAM_API __attribute__((visibility("default")))
#endif

#ifdef __cplusplus
extern "C" {
#endif

/** Version of this interface; bumped when a function's meaning or a struct's layout changes.
 * 2: poleslam_load_map localises on the loaded map (1 answered POLESLAM_E_UNSUPPORTED), on the
 *    handle's backend, and poleslam_reset after it keeps that map. Layouts and the other
 *    functions are as in 1. */
#define POLESLAM_API_VERSION 2

/** Status codes. */
enum {
  POLESLAM_OK = 0,
  POLESLAM_E_INVALID_ARGUMENT = -1, /**< NULL handle/pointer, NaN, count out of range */
  POLESLAM_E_CONFIG = -2,           /**< unknown setting, bad value, inconsistent settings */
  POLESLAM_E_OUT_OF_MEMORY = -3,
  POLESLAM_E_BACKEND = -4,    /**< the compute backend failed (CUDA error, no device) */
  POLESLAM_E_CAPACITY = -5,   /**< more items than fit: the extra ones were dropped */
  POLESLAM_E_IO = -6,         /**< a map file could not be read or written */
  POLESLAM_E_CORRUPT = -7,    /**< a map file is damaged, cut short or of another version */
  POLESLAM_E_UNSUPPORTED = -8 /**< not available in this build or mode */
};

/** The filter. Opaque. */
typedef struct poleslam_filter poleslam_filter;

/** One pole seen by the scanner (scanner frame S). */
typedef struct poleslam_observation {
  float range_m;     /**< > 0, from the scanner's origin */
  float bearing_rad; /**< from the scanner's x axis, CCW positive */
  int32_t known_id;  /**< the pole's id where the data set knows it, else -1 */
} poleslam_observation;

/** One pole of the map (world frame W). */
typedef struct poleslam_landmark {
  double x_m;
  double y_m;
  double cov_xx_m2; /**< position covariance; 0 in thesis mode */
  double cov_xy_m2;
  double cov_yy_m2;
  int32_t seen_count; /**< sightings behind the estimate */
  int32_t id;         /**< the pole's known id, or -1 */
} poleslam_landmark;

/** Counters of a handle (all monotonic since create). */
typedef struct poleslam_stats {
  uint64_t predictions;
  uint64_t updates;
  uint64_t resamples;
  uint64_t rejected_inputs;       /**< motion inputs or scans refused for bad values */
  uint64_t rejected_observations; /**< single observations refused (NaN, out of range) */
  uint64_t dropped_observations;  /**< observations beyond a scan's capacity (dropped) */
  uint64_t map_full_drops;        /**< new landmarks a full particle map could not take */
  double neff;                    /**< effective sample size before the last resampling */
  int32_t landmark_count;         /**< poles in the map now (poleslam_get_map) */
  int32_t max_observations;       /**< capacity of one scan (extra observations are dropped) */
} poleslam_stats;

/** The interface version the library implements (POLESLAM_API_VERSION it was built with). */
POLESLAM_API int poleslam_api_version(void);

/** Short name of a status code ("ok", "invalid_argument", ...); never NULL. */
POLESLAM_API const char* poleslam_status_name(int status);

/** Creates a filter.
 * `config`: NULL or "" for the defaults, else settings as NAME=VALUE items separated by newlines,
 *   ';' or ','. The names are those of `poleslam --param` and of a YAML `filter:` mapping
 *   (docs/config.md), e.g. "particles=500; mode=thesis; mount_x_m=0.49; seed=7", plus
 *   `backend=cpu|cuda` (default cpu). Unknown names and bad values are errors.
 * `error`, `error_size`: optional buffer for the reason of a failure (NUL-terminated, truncated).
 * @return POLESLAM_OK with *out set; POLESLAM_E_CONFIG, POLESLAM_E_OUT_OF_MEMORY,
 *   POLESLAM_E_BACKEND or POLESLAM_E_INVALID_ARGUMENT (out NULL) with *out NULL. */
POLESLAM_API int poleslam_create(const char* config, poleslam_filter** out, char* error,
                                 int32_t error_size);

/** Destroys a filter (NULL: nothing). The handle is invalid afterwards. */
POLESLAM_API void poleslam_destroy(poleslam_filter* handle);

/** What the last failing call on this handle reported; "" after success. Valid until the next
 * call on the handle. */
POLESLAM_API const char* poleslam_last_error(const poleslam_filter* handle);

/** Restarts at a pose with an empty map (no allocation). After poleslam_load_map: moves the
 * localiser's cloud to the pose and keeps the loaded map. */
POLESLAM_API int poleslam_reset(poleslam_filter* handle, double x_m, double y_m, double theta_rad);

/** Motion: rotation of each wheel since the previous motion input, in radians at the wheel
 * (after the gear), positive when the wheel drives the robot forward. */
POLESLAM_API int poleslam_predict_wheels(poleslam_filter* handle, uint64_t stamp_us,
                                         double left_rad, double right_rad);

/** Motion: a body twist held for dt_s seconds (dt_s > 0). */
POLESLAM_API int poleslam_predict_twist(poleslam_filter* handle, uint64_t stamp_us, double v_mps,
                                        double omega_radps, double dt_s);

/** Measurement: the `count` poles one scan saw (count 0: the scan saw no pole, which is evidence
 * too). More than max_observations: the first ones are used, the rest dropped and counted, and
 * the call returns POLESLAM_E_CAPACITY after updating. */
POLESLAM_API int poleslam_update(poleslam_filter* handle, uint64_t stamp_us,
                                 const poleslam_observation* obs, int32_t count);

/** One iteration: a wheel motion input, then (when `obs` is not NULL) the scan taken at its end.
 * `obs` NULL: motion only (no scan arrived; count must be 0). */
POLESLAM_API int poleslam_step_wheels(poleslam_filter* handle, uint64_t stamp_us, double left_rad,
                                      double right_rad, const poleslam_observation* obs,
                                      int32_t count);

/** One iteration with a twist input (see poleslam_step_wheels). */
POLESLAM_API int poleslam_step_twist(poleslam_filter* handle, uint64_t stamp_us, double v_mps,
                                     double omega_radps, double dt_s,
                                     const poleslam_observation* obs, int32_t count);

/** The pose estimate: pose[3] = {x_m, y_m, theta_rad} (theta in (-pi, pi]), and, when `cov` is not
 * NULL, its covariance cov[9], row-major over (x, y, theta) [m^2, m rad, rad^2]. *stamp_us (may be
 * NULL): the stamp of the input it reflects. */
POLESLAM_API int poleslam_get_pose(const poleslam_filter* handle, double pose[3], double cov[9],
                                   uint64_t* stamp_us);

/** The map: every pole the filter has confirmed. Copies min(total, capacity) poles to out[] and
 * sets *total (may be NULL). @return POLESLAM_OK, or POLESLAM_E_CAPACITY when capacity < total
 * (out holds the first `capacity`); out may be NULL with capacity 0 to ask for the total. */
POLESLAM_API int poleslam_get_map(const poleslam_filter* handle, poleslam_landmark* out,
                                  int32_t capacity, int32_t* total);

POLESLAM_API int poleslam_get_stats(const poleslam_filter* handle, poleslam_stats* out);

/** Saves the map (docs/map_format.md: versioned, checksummed, replaced atomically: the old file
 * or the new one, never a part). @return POLESLAM_OK or POLESLAM_E_IO. */
POLESLAM_API int poleslam_save_map(const poleslam_filter* handle, const char* path);

/** Loads a saved map (poleslam_save_map, `poleslam sim --save-map`, poleslamd) and from now on
 * localises on it: the map stays fixed, no pole is added or moved (docs/localisation.md), and may
 * hold more poles than SLAM's 20 per particle (up to the setting loc_map_capacity). The handle's
 * settings apply (particles, noise, mount, ...). The start: by default tracking from the handle's
 * current pose estimate, spread by initial_sigma_xy_m / initial_sigma_theta_rad (call
 * poleslam_reset first to set where the robot stands); with the setting loc_global_start=true an
 * unknown start (particles over the whole map, every heading; needs many particles). Afterwards
 * the step functions localise, poleslam_get_map returns the loaded map, poleslam_reset moves the
 * cloud and keeps the map, poleslam_save_map writes the map (source "localisation"). Localisation
 * weighs its particles where `backend` says (cuda: on the GPU, the same results).
 * Not a step: it allocates (the localiser's particles and map grid).
 * @return POLESLAM_OK; POLESLAM_E_IO (unreadable), POLESLAM_E_CORRUPT (damaged, cut short, other
 *   version), POLESLAM_E_CAPACITY (more poles than loc_map_capacity), POLESLAM_E_INVALID_ARGUMENT
 *   (no path, no pole, a pole out of float range), POLESLAM_E_OUT_OF_MEMORY; on any failure the
 *   filter carries on as it was. */
POLESLAM_API int poleslam_load_map(poleslam_filter* handle, const char* path);

/** Reads a map file without a handle: min(total, capacity) poles into out[], *total (may be
 * NULL) the file's pole count. @return POLESLAM_OK, POLESLAM_E_CAPACITY (capacity < total),
 * POLESLAM_E_IO, POLESLAM_E_CORRUPT, POLESLAM_E_INVALID_ARGUMENT. `error` as in create. */
POLESLAM_API int poleslam_read_map_file(const char* path, poleslam_landmark* out, int32_t capacity,
                                        int32_t* total, char* error, int32_t error_size);

#ifdef __cplusplus
}
#endif

#endif /* POLESLAM_POLESLAM_H */
