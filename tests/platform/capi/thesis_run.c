/* A C program that knows only poleslam/poleslam_thesis.h and libpoleslam_thesis.so: it replays a
 * simulated run (a PoleSLAM text log, docs/log_format.md) through the thesis's own entry points
 * in the thesis's units, as the LabVIEW program did, and scores the pose against the truth.
 *
 *   thesis_run LOG [PARTICLES] [MAX_RMSE_M]
 *
 * Loop: every odometry record is one iteration: SLAM() when a scan was taken at its time,
 * withoutMeasurements() otherwise. The thesis's frame starts at (0, 0, pi/2): the truth is moved
 * into it (the first truth pose is the start) before comparing. Exits 0 when the position RMSE
 * over the SLAM iterations is at most MAX_RMSE_M (default 0.10 m, the thesis mode's contract on
 * the default world), 1 otherwise, 2 on bad input. Prints the figures.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "poleslam/poleslam_thesis.h"

#define MAX_OBS 64

typedef struct {
  char type; /* 'o' odom, 's' observation, 'e' empty scan, 't' truth */
  double t, a, b, c;
} record;

static record* records;
static size_t record_count, record_cap;

static int push(record r) {
  if (record_count == record_cap) {
    size_t cap = record_cap ? 2 * record_cap : 4096;
    record* p = (record*)realloc(records, cap * sizeof *p);
    if (!p) return 0;
    records = p;
    record_cap = cap;
  }
  records[record_count++] = r;
  return 1;
}

int main(int argc, char** argv) {
  if (argc < 2) {
    fprintf(stderr, "usage: %s LOG [PARTICLES] [MAX_RMSE_M]\n", argv[0]);
    return 2;
  }
  const int particles = argc > 2 ? atoi(argv[2]) : 1000;
  const double max_rmse = argc > 3 ? atof(argv[3]) : 0.10;
  FILE* f = fopen(argv[1], "r");
  if (!f) {
    perror(argv[1]);
    return 2;
  }
  /* The thesis's interface has no configuration: the robot's geometry and the scanner mount of
   * the log go in through the environment, as a site would set them. */
  static char config[1024] = "";
  char line[512];
  while (fgets(line, sizeof line, f)) {
    record r = {0, 0, 0, 0, 0};
    char name[64];
    double v;
    if (sscanf(line, "odom,%lf,%lf,%lf", &r.t, &r.a, &r.b) == 3) {
      r.type = 'o';
    } else if (sscanf(line, "obs,%lf,%lf,%lf", &r.t, &r.a, &r.b) == 3) {
      r.type = 's';
    } else if (sscanf(line, "scan,%lf", &r.t) == 1) {
      r.type = 'e';
    } else if (sscanf(line, "truth,%lf,%lf,%lf,%lf", &r.t, &r.a, &r.b, &r.c) == 4) {
      r.type = 't';
    } else if (sscanf(line, "param,%63[^,],%lf", name, &v) == 2) {
      const char* keep[] = {"wheel_radius_m", "track_width_m", "max_range_m",  "fov_rad",
                            "mount_x_m",      "mount_y_m",     "mount_yaw_rad"};
      size_t i;
      for (i = 0; i < sizeof keep / sizeof keep[0]; ++i) {
        if (strcmp(name, keep[i]) == 0) {
          char item[128];
          snprintf(item, sizeof item, "%s=%.9g;", name, v);
          strncat(config, item, sizeof config - strlen(config) - 1);
        }
      }
      continue;
    } else {
      continue;
    }
    if (!push(r)) {
      fprintf(stderr, "out of memory\n");
      return 2;
    }
  }
  fclose(f);
  /* No mount in the log: a robot-frame log (scanner at the centre), not the thesis's 49 cm. */
  if (!strstr(config, "mount_x_m"))
    strncat(config, "mount_x_m=0;", sizeof config - strlen(config) - 1);
  if (setenv("POLESLAM_THESIS_CONFIG", config, 1) != 0) return 2;

  if (init(particles) != 1) {
    fprintf(stderr, "init failed: %s\n", poleslam_thesis_last_error());
    return 2;
  }
  double x0 = 0, y0 = 0, th0 = 0;
  int have_start = 0;
  double err2 = 0.0, worst = 0.0;
  long slam_calls = 0, odo_calls = 0, scored = 0;
  float me[2 * MAX_OBS];
  size_t i = 0;
  while (i < record_count) {
    const record* r = &records[i];
    if (r->type == 't' && !have_start) { /* the first truth pose is where the thesis starts */
      x0 = r->a;
      y0 = r->b;
      th0 = r->c;
      have_start = 1;
    }
    if (r->type != 'o') {
      ++i; /* truth between iterations, or a scan with no odometry of its own (none here) */
      continue;
    }
    /* Odometry at t; the scan and the truth of t follow among the next records of that time. */
    const double t = r->t;
    const float fiL = (float)r->a, fiR = (float)r->b;
    int n = 0, has_scan = 0, has_truth = 0;
    double truth[3] = {0, 0, 0};
    size_t j = i + 1;
    for (; j < record_count && records[j].t == t; ++j) {
      const record* q = &records[j];
      if (q->type == 's' && n < MAX_OBS) {
        me[2 * n] = (float)q->b;               /* bearing [rad] */
        me[2 * n + 1] = (float)(q->a * 100.0); /* range [cm] */
        ++n;
        has_scan = 1;
      } else if (q->type == 'e') {
        has_scan = 1;
      } else if (q->type == 't') {
        truth[0] = q->a;
        truth[1] = q->b;
        truth[2] = q->c;
        has_truth = 1;
      }
    }
    float pCent[3];
    float l[1] = {0};
    if (has_scan) {
      SLAM(pCent, fiR, fiL, 0.02f, (unsigned long)slam_calls, n, me, l);
      ++slam_calls;
    } else {
      withoutMeasurements(pCent, fiR, fiL, 0.02f);
      ++odo_calls;
    }
    if (isnan(pCent[0])) {
      fprintf(stderr, "no estimate: %s\n", poleslam_thesis_last_error());
      return 1;
    }
    if (has_scan && has_truth && have_start) {
      /* Truth in the thesis's frame: the start pose becomes (0, 0, pi/2), lengths in cm. */
      const double rot = acos(0.0) - th0;
      const double dx = truth[0] - x0, dy = truth[1] - y0;
      const double xt = (cos(rot) * dx - sin(rot) * dy) * 100.0;
      const double yt = (sin(rot) * dx + cos(rot) * dy) * 100.0;
      const double e2 =
          ((pCent[1] - xt) * (pCent[1] - xt) + (pCent[2] - yt) * (pCent[2] - yt)) / 1e4; /* m^2 */
      err2 += e2;
      if (e2 > worst) worst = e2;
      ++scored;
    }
    i = j;
  }
  freeP(0);
  free(records);
  if (scored == 0) {
    fprintf(stderr, "no SLAM iteration could be scored (no truth in the log?)\n");
    return 1;
  }
  const double rmse = sqrt(err2 / (double)scored);
  printf(
      "thesis entry points: %ld SLAM + %ld withoutMeasurements calls, %d particles, "
      "pose RMSE %.4f m (max error %.4f m) over %ld scans, contract <= %.3f m\n",
      slam_calls, odo_calls, particles, rmse, sqrt(worst), scored, max_rmse);
  return rmse <= max_rmse ? 0 : 1;
}
