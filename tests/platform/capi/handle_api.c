/* A C program that knows only poleslam/poleslam.h and libpoleslam.so: the handle API's
 * contract, error paths included. Drives a robot around a square of four poles with the
 * scanner 0.3 m ahead of the axle. Exits 0 when every check holds, 1 otherwise (each failure is
 * printed with its line). Usage: handle_api [TEMP_DIR] (default /tmp).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "poleslam/poleslam.h"

static int failures;
#define CHECK(cond)                                                     \
  do {                                                                  \
    if (!(cond)) {                                                      \
      fprintf(stderr, "handle_api.c:%d: FAILED %s\n", __LINE__, #cond); \
      ++failures;                                                       \
    }                                                                   \
  } while (0)

static const double kPoles[4][2] = {{3.0, 3.0}, {-3.0, 3.0}, {-3.0, -3.0}, {3.0, -3.0}};
static const double kMount = 0.3;

/* The poles a scanner at the front of a robot at (x, y, th) sees, in the scanner frame. */
static int observe(double x, double y, double th, poleslam_observation* obs) {
  int n = 0, k;
  const double sx = x + kMount * cos(th), sy = y + kMount * sin(th);
  for (k = 0; k < 4; ++k) {
    const double dx = kPoles[k][0] - sx, dy = kPoles[k][1] - sy;
    double b = atan2(dy, dx) - th;
    b = atan2(sin(b), cos(b));
    if (fabs(b) > 1.5) continue;
    obs[n].range_m = (float)hypot(dx, dy);
    obs[n].bearing_rad = (float)b;
    obs[n].known_id = -1;
    ++n;
  }
  return n;
}

/* Drives a circle of radius 1 m around the origin (0.5 m/s, 10 Hz) from (0, -1, 0) through
 * poleslam_step_wheels, scanning every step (obs[8]: the last scan's poles), checking each
 * estimate's stamp and covariance. @return the largest position error against the truth. */
static double drive_circle(poleslam_filter* f, poleslam_observation* obs) {
  const double r_wheel = 0.10, track = 0.53, v = 0.5, w = 0.5, dt = 0.1;
  double x = 0.0, y = -1.0, th = 0.0, err_max = 0.0;
  int step;
  for (step = 1; step <= 250; ++step) {
    const double ds = v * dt, dth = w * dt;
    const double right = (ds + 0.5 * track * dth) / r_wheel,
                 left = (ds - 0.5 * track * dth) / r_wheel;
    x += ds * cos(th + 0.5 * dth);
    y += ds * sin(th + 0.5 * dth);
    th = atan2(sin(th + dth), cos(th + dth));
    const int n = observe(x, y, th, obs);
    const int rc = poleslam_step_wheels(f, (uint64_t)step * 100000u, left, right, obs, n);
    CHECK(rc == POLESLAM_OK);
    if (rc != POLESLAM_OK) fprintf(stderr, "step %d: %s\n", step, poleslam_last_error(f));
    double pose[3], cov[9];
    uint64_t stamp = 0;
    CHECK(poleslam_get_pose(f, pose, cov, &stamp) == POLESLAM_OK);
    CHECK(stamp == (uint64_t)step * 100000u);
    CHECK(cov[0] >= 0.0 && cov[4] >= 0.0 && cov[8] >= 0.0 && cov[1] == cov[3]);
    const double e = hypot(pose[0] - x, pose[1] - y);
    if (e > err_max) err_max = e;
  }
  return err_max;
}

int main(int argc, char** argv) {
  const char* dir = argc > 1 ? argv[1] : "/tmp";
  char error[256];
  poleslam_filter* f = NULL;

  CHECK(poleslam_api_version() == POLESLAM_API_VERSION);
  CHECK(strcmp(poleslam_status_name(POLESLAM_E_CORRUPT), "corrupt") == 0);

  /* A configuration error names the setting and leaves no handle. */
  CHECK(poleslam_create("particles=200; sigma_rnage_m=0.01", &f, error, sizeof error) ==
        POLESLAM_E_CONFIG);
  CHECK(f == NULL);
  CHECK(strstr(error, "sigma_rnage_m") != NULL);
  CHECK(poleslam_create("particles=many", &f, error, sizeof error) == POLESLAM_E_CONFIG);
  CHECK(strstr(error, "particles") != NULL);
  CHECK(poleslam_create("backend=quantum", &f, error, sizeof error) == POLESLAM_E_CONFIG);
  CHECK(poleslam_create(NULL, NULL, error, sizeof error) == POLESLAM_E_INVALID_ARGUMENT);
  /* Settings the runtime applies, which this API would ignore, are refused by name. */
  CHECK(poleslam_create("gyro_turn=true", &f, error, sizeof error) == POLESLAM_E_CONFIG);
  CHECK(strstr(error, "gyro_turn") != NULL);
  CHECK(poleslam_create("twist_delay_s=0.1", &f, error, sizeof error) == POLESLAM_E_CONFIG);
  CHECK(strstr(error, "twist_delay_s") != NULL);
  CHECK(f == NULL);

  CHECK(poleslam_create("particles=300\nseed=5; mount_x_m=0.3, threads=2", &f, error,
                        sizeof error) == POLESLAM_OK);
  if (f == NULL) {
    fprintf(stderr, "create failed: %s\n", error);
    return 1;
  }

  /* Drive a circle of radius 1 m around the origin, scanning every step. */
  poleslam_observation obs[8];
  CHECK(poleslam_reset(f, 0.0, -1.0, 0.0) == POLESLAM_OK);
  const double err_max = drive_circle(f, obs);
  CHECK(err_max < 0.15); /* noise-free odometry and poles: the filter stays on the circle */

  int32_t total = -1;
  poleslam_landmark map[16];
  CHECK(poleslam_get_map(f, NULL, 0, &total) == POLESLAM_E_CAPACITY || total == 0);
  CHECK(total == 4);
  CHECK(poleslam_get_map(f, map, 16, &total) == POLESLAM_OK);
  int k, found = 0;
  for (k = 0; k < total && k < 16; ++k) {
    int p;
    for (p = 0; p < 4; ++p) {
      if (hypot(map[k].x_m - kPoles[p][0], map[k].y_m - kPoles[p][1]) < 0.1) ++found;
    }
  }
  CHECK(found == 4);
  CHECK(poleslam_get_map(f, map, 2, &total) == POLESLAM_E_CAPACITY);

  /* Bad input is refused and counted; the estimate is untouched. */
  double before[3], after[3];
  poleslam_stats st;
  CHECK(poleslam_get_pose(f, before, NULL, NULL) == POLESLAM_OK);
  CHECK(poleslam_predict_wheels(f, 26000000u, NAN, 0.0) == POLESLAM_E_INVALID_ARGUMENT);
  CHECK(strlen(poleslam_last_error(f)) > 0);
  CHECK(poleslam_predict_twist(f, 26000000u, 0.1, 0.0, -1.0) == POLESLAM_E_INVALID_ARGUMENT);
  CHECK(poleslam_update(f, 26000000u, NULL, 3) == POLESLAM_E_INVALID_ARGUMENT);
  CHECK(poleslam_get_pose(f, after, NULL, NULL) == POLESLAM_OK);
  CHECK(memcmp(before, after, sizeof before) == 0);
  CHECK(poleslam_get_stats(f, &st) == POLESLAM_OK);
  CHECK(st.rejected_inputs >= 2);
  CHECK(st.updates == 250);
  CHECK(st.landmark_count == 4);

  /* A scan with more poles than a scan holds: the extra ones are dropped and counted. */
  poleslam_observation many[80];
  for (k = 0; k < 80; ++k) many[k] = obs[0];
  CHECK(poleslam_update(f, 26100000u, many, 80) == POLESLAM_E_CAPACITY);
  CHECK(poleslam_get_stats(f, &st) == POLESLAM_OK);
  CHECK(st.dropped_observations == (uint64_t)(80 - st.max_observations));

  /* Save the map, read it back without a handle; a damaged copy is refused. */
  char path[512], bad[512];
  snprintf(path, sizeof path, "%s/poleslam_handle_api.map", dir);
  snprintf(bad, sizeof bad, "%s/poleslam_handle_api_bad.map", dir);
  CHECK(poleslam_get_map(f, map, 16, &total) == POLESLAM_OK);
  CHECK(poleslam_save_map(f, path) == POLESLAM_OK);
  poleslam_landmark back[16];
  CHECK(poleslam_read_map_file(path, back, 16, &total, error, sizeof error) == POLESLAM_OK);
  CHECK(total == 4);
  CHECK(back[0].x_m == map[0].x_m); /* the file keeps the exact value */
  CHECK(back[3].cov_yy_m2 == map[3].cov_yy_m2);
  FILE* in = fopen(path, "rb");
  FILE* out = fopen(bad, "wb");
  CHECK(in != NULL && out != NULL);
  if (in && out) {
    int c, pos = 0;
    while ((c = fgetc(in)) != EOF) fputc(pos++ == 60 ? (c == '1' ? '2' : '1') : c, out);
  }
  if (in) fclose(in);
  if (out) fclose(out);
  CHECK(poleslam_read_map_file(bad, back, 16, &total, error, sizeof error) == POLESLAM_E_CORRUPT);
  CHECK(strstr(error, "poleslam_handle_api_bad.map") != NULL);
  CHECK(poleslam_load_map(f, bad) == POLESLAM_E_CORRUPT);
  CHECK(poleslam_load_map(f, "/nonexistent/x.map") == POLESLAM_E_IO);
  CHECK(poleslam_save_map(f, "/nonexistent/folder/x.map") == POLESLAM_E_IO);
  /* The failed loads left the SLAM filter as it was. */
  CHECK(poleslam_get_map(f, map, 16, &total) == POLESLAM_OK && total == 4);

  /* Localisation only, on the saved map, in a new handle (a robot started again): tracking
   * from the pose it stands at, the map fixed. */
  poleslam_filter* g = NULL;
  CHECK(poleslam_create("particles=300; seed=6; mount_x_m=0.3", &g, error, sizeof error) ==
        POLESLAM_OK);
  if (g == NULL) {
    fprintf(stderr, "create failed: %s\n", error);
    return 1;
  }
  CHECK(poleslam_load_map(g, bad) == POLESLAM_E_CORRUPT);
  CHECK(poleslam_reset(g, 0.0, -1.0, 0.0) == POLESLAM_OK);
  CHECK(poleslam_load_map(g, path) == POLESLAM_OK);
  CHECK(poleslam_get_map(g, back, 16, &total) == POLESLAM_OK);
  CHECK(total == 4);
  CHECK(back[0].x_m == map[0].x_m); /* the loaded map, exactly */
  const double loc_err_max = drive_circle(g, obs);
  CHECK(loc_err_max < 0.05);
  /* Still the four poles, exactly where the file put them: the localiser adds and moves none. */
  CHECK(poleslam_get_map(g, back, 16, &total) == POLESLAM_OK);
  CHECK(total == 4);
  for (k = 0; k < 4 && k < total; ++k)
    CHECK(back[k].x_m == map[k].x_m && back[k].y_m == map[k].y_m);
  CHECK(poleslam_get_stats(g, &st) == POLESLAM_OK);
  CHECK(st.updates == 250);
  CHECK(st.landmark_count == 4);
  CHECK(poleslam_save_map(g, path) == POLESLAM_OK); /* the map it localised on */
  CHECK(poleslam_read_map_file(path, back, 16, &total, error, sizeof error) == POLESLAM_OK);
  CHECK(total == 4);
  /* A map of no pole (saved by a filter that saw nothing) is refused; the handle localises on. */
  poleslam_filter* fresh = NULL;
  char empty[512];
  snprintf(empty, sizeof empty, "%s/poleslam_handle_api_empty.map", dir);
  CHECK(poleslam_create("particles=10", &fresh, error, sizeof error) == POLESLAM_OK);
  CHECK(fresh != NULL && poleslam_save_map(fresh, empty) == POLESLAM_OK);
  CHECK(poleslam_load_map(g, empty) == POLESLAM_E_INVALID_ARGUMENT);
  CHECK(strstr(poleslam_last_error(g), "no pole") != NULL);
  CHECK(poleslam_get_map(g, back, 16, &total) == POLESLAM_OK && total == 4);
  poleslam_destroy(fresh);
  poleslam_destroy(g);
  remove(path);
  remove(bad);
  remove(empty);

  /* NULL handles are refused, never dereferenced. */
  CHECK(poleslam_predict_wheels(NULL, 0, 0.0, 0.0) == POLESLAM_E_INVALID_ARGUMENT);
  CHECK(poleslam_get_pose(NULL, before, NULL, NULL) == POLESLAM_E_INVALID_ARGUMENT);
  poleslam_destroy(f);
  poleslam_destroy(NULL);

  printf("handle API: %s (%d failures), max pose error %.4f m (SLAM), %.4f m (localisation)\n",
         failures ? "FAILED" : "ok", failures, err_max, loc_err_max);
  return failures ? 1 : 0;
}
