// Association, map bookkeeping and pruning on constructed cases (both modes).
#include <doctest/doctest.h>

#include <cmath>
#include <cstddef>
#include <cstring>
#include <random>

#include "estimator/particle_filter_cpu.hpp"
#include "estimator/particle_steps.hpp"
#include "estimator/step_setup.hpp"
#include "units/angle.hpp"

using namespace poleslam::estimator;

namespace {

struct Fixture {
  FilterConfig cfg;
  UpdateParams u;
  Particle p{};
  ParticleUpdateStats st{};
  uint32_t scan_index = 0;
  Fixture() {
    cfg.sensor.sigma_range_m = 0.05f;
    cfg.sensor.sigma_bearing_rad = 0.01f;
    u = make_update_params(cfg);
    particle_reset(&p, Pose2{0.0f, 0.0f, 0.0f});
  }
  void add_landmark(float x, float y, float var, int32_t seen) {
    const int32_t k = p.n++;
    particle_set_landmark(&p, k, x, y, var, 0.0f, var, 0, -1, static_cast<uint32_t>(k));
    p.seen[k] = seen;
  }
  // Observation of world point (x, y) from the particle pose, exact.
  static Observation obs_of(const Pose2& pose, float x, float y, int32_t id = -1) {
    Observation o;
    o.range_m = std::hypot(x - pose.x_m, y - pose.y_m);
    o.bearing_rad = wrap_angle(std::atan2(y - pose.y_m, x - pose.x_m) - pose.theta_rad);
    o.known_id = id;
    return o;
  }
  // A scan of two exact observations of world points.
  Scan two_obs(float x0, float y0, float x1, float y1) const {
    Scan s;
    s.count = 2;
    s.obs[0] = obs_of(p.pose, x0, y0);
    s.obs[1] = obs_of(p.pose, x1, y1);
    return s;
  }
  // The Mahalanobis gates alone, one landmark at (4, 0), and an observation 3.4 range sigma off
  // it: d2 ~ 11.6, between the gate (9.21) and the new-landmark threshold (13.8). @return it.
  Scan run_ambiguous_band() {
    cfg.fastslam.same_pole_m = 0.0f;
    u = make_update_params(cfg);
    add_landmark(4.0f, 0.0f, 0.0001f, 5);
    Scan s;
    s.count = 1;
    s.obs[0] = obs_of(p.pose, 4.0f + 3.4f * 0.05f, 0.0f);
    run(s);
    return s;
  }
  void run(const Scan& scan, Mode mode = Mode::kFastSlam1) {
    ScanContext sc;
    make_scan_context(scan, cfg.sensor, ++scan_index, &sc);
    if (mode == Mode::kFastSlam1) {
      fastslam1_update_particle(&p, sc, u, &st);
    } else {
      thesis_update_particle(&p, sc, u, &st);
    }
  }
};

}  // namespace

TEST_CASE("each observation goes to its own nearby landmark") {
  Fixture f;
  f.add_landmark(3.0f, 0.0f, 0.01f, 5);
  f.add_landmark(3.0f, 1.0f, 0.01f, 5);
  Scan s;
  s.count = 2;
  s.obs[0] = Fixture::obs_of(f.p.pose, 3.02f, 1.01f);  // near landmark 1
  s.obs[1] = Fixture::obs_of(f.p.pose, 2.98f, 0.02f);  // near landmark 0
  f.run(s);
  REQUIRE(f.p.n == 2);
  CHECK(f.p.seen[0] == 6);
  CHECK(f.p.seen[1] == 6);
  // Each landmark moved towards its own observation, not the other one.
  CHECK(f.p.ly[1] > 1.0f);
  CHECK(f.p.ly[1] < 1.01f);
  CHECK(f.p.lx[0] < 3.0f);
}

TEST_CASE(
    "two observations competing for one landmark: the closer wins, the other does not merge") {
  Fixture f;
  f.add_landmark(4.0f, 0.0f, 0.01f, 5);
  f.run(f.two_obs(4.10f, 0.0f, 4.01f, 0.0f));
  CHECK(f.p.seen[0] == 6);  // used once only
  // Updated towards the closer observation (4.01), much less than half way to 4.10.
  CHECK(f.p.lx[0] == doctest::Approx(4.01f).epsilon(0.003));
  CHECK(f.p.n == 1);  // 4.10 sits within the new-landmark threshold: no duplicate landmark
}

TEST_CASE("a far observation starts a new landmark with covariance G R G^T") {
  Fixture f;
  f.add_landmark(4.0f, 0.0f, 0.01f, 5);
  const float lw0 = f.p.log_w;
  Scan s;
  s.count = 1;
  s.obs[0] = Fixture::obs_of(f.p.pose, 2.0f, 3.0f);
  f.run(s);
  REQUIRE(f.p.n == 2);
  CHECK(f.p.lx[1] == doctest::Approx(2.0f).epsilon(1e-4));
  CHECK(f.p.ly[1] == doctest::Approx(3.0f).epsilon(1e-4));
  CHECK(f.p.seen[1] == 1);
  const double r = std::hypot(2.0, 3.0);
  // Variance along the line of sight is sigma_r^2, across it (r sigma_b)^2: trace adds up.
  CHECK(f.p.pxx[1] + f.p.pyy[1] ==
        doctest::Approx(0.05 * 0.05 + r * r * 0.01 * 0.01).epsilon(1e-4));
  CHECK(f.p.log_w == doctest::Approx(lw0 + f.cfg.fastslam.new_landmark_log_likelihood));
}

TEST_CASE("an observation in the ambiguous band changes only the weight") {
  Fixture f;
  (void)f.run_ambiguous_band();
  CHECK(f.p.n == 1);
  CHECK(f.p.seen[0] == 5);
  CHECK(f.p.log_w == doctest::Approx(f.cfg.fastslam.unmatched_log_likelihood));
}

TEST_CASE("new_landmark_margin: the charge is a match at the new-landmark gate, less the margin") {
  // Log N at squared distance 13.8 for R = diag(sd_r^2, (r sd_b)^2), less the margin: it follows
  // the sensor's precision (a sensor ten times noisier in both is charged 2 ln 100 = 9.2 more),
  // for new landmarks and for the ambiguous band alike.
  auto charge = [](float sd_r, float sd_b, float r, float margin) {
    return -0.5 * 13.8 - std::log(2.0 * poleslam::units::kPi) -
           0.5 * std::log(double(sd_r) * sd_r * r * r * sd_b * sd_b) - margin;
  };
  for (const float scale : {1.0f, 10.0f}) {
    Fixture f;
    f.cfg.sensor.sigma_range_m *= scale;
    f.cfg.sensor.sigma_bearing_rad *= scale;
    f.cfg.fastslam.new_landmark_margin = 7.9f;
    f.u = make_update_params(f.cfg);
    f.add_landmark(4.0f, 0.0f, 0.01f, 5);
    Scan s;
    s.count = 1;
    s.obs[0] = Fixture::obs_of(f.p.pose, 2.0f, 3.0f);  // far from the landmark: a new one
    f.run(s);
    REQUIRE(f.p.n == 2);
    const float r = std::hypot(2.0f, 3.0f);
    CHECK(f.p.log_w == doctest::Approx(charge(f.cfg.sensor.sigma_range_m,
                                              f.cfg.sensor.sigma_bearing_rad, r, 7.9f))
                           .epsilon(1e-5));
  }
  // The ambiguous band (see above) is charged the same way.
  Fixture f;
  f.cfg.fastslam.new_landmark_margin = 7.9f;
  const Scan s = f.run_ambiguous_band();
  CHECK(f.p.n == 1);
  CHECK(f.p.log_w == doctest::Approx(charge(0.05f, 0.01f, s.obs[0].range_m, 7.9f)).epsilon(1e-5));
}

TEST_CASE("within same_pole_m an observation is its landmark, whatever the configured noise") {
  // The same 17 cm offset as the ambiguous band above (d2 ~ 11.6) and a noise configured ten
  // times too low (d2 ~ 1160): with the floor the pole is matched and moves, never mapped twice.
  for (const float scale : {1.0f, 0.1f}) {
    Fixture f;
    f.cfg.sensor.sigma_range_m *= scale;
    f.cfg.sensor.sigma_bearing_rad *= scale;
    f.u = make_update_params(f.cfg);
    f.add_landmark(4.0f, 0.0f, 0.0001f, 5);
    Scan s;
    s.count = 1;
    s.obs[0] = Fixture::obs_of(f.p.pose, 4.0f + 3.4f * 0.05f, 0.0f);
    f.run(s);
    CHECK(f.p.n == 1);
    CHECK(f.p.seen[0] == 6);
    CHECK(f.p.lx[0] > 4.0f);
  }
  // Beyond same_pole_m and beyond the new-landmark gate: a second pole.
  Fixture f;
  f.add_landmark(4.0f, 0.0f, 0.0001f, 5);
  Scan s;
  s.count = 1;
  s.obs[0] = Fixture::obs_of(f.p.pose, 4.0f, 0.6f);
  f.run(s);
  CHECK(f.p.n == 2);
}

TEST_CASE("known ids associate by id, whatever the distance") {
  Fixture f;
  f.add_landmark(4.0f, 0.0f, 0.01f, 5);
  f.p.id[0] = 7;
  Scan s;
  s.count = 2;
  s.obs[0] = Fixture::obs_of(f.p.pose, 4.0f, 0.5f, 7);   // 0.5 m off but id 7
  s.obs[1] = Fixture::obs_of(f.p.pose, 4.0f, 0.05f, 9);  // close but a different id: new
  f.run(s);
  REQUIRE(f.p.n == 2);
  CHECK(f.p.seen[0] == 6);
  CHECK(f.p.id[1] == 9);
}

TEST_CASE("map-full policies") {
  SUBCASE("drop: the observation is ignored and counted") {
    Fixture f;
    f.cfg.map_full = MapFullPolicy::kDropObservation;
    f.u = make_update_params(f.cfg);
    for (int k = 0; k < kMaxLandmarks; ++k) f.add_landmark(-1.0f * k - 1.0f, 5.0f, 0.01f, 1);
    Scan s;
    s.count = 1;
    s.obs[0] = Fixture::obs_of(f.p.pose, 3.0f, -2.0f);
    f.run(s);
    CHECK(f.p.n == kMaxLandmarks);
    CHECK(f.st.map_full_drops == 1);
    for (int k = 0; k < kMaxLandmarks; ++k) CHECK(f.p.lx[k] < 0.0f);
  }
  SUBCASE("replace weakest: a tentative landmark is evicted, confirmed ones never") {
    Fixture f;
    f.cfg.map_full = MapFullPolicy::kReplaceTentative;
    f.u = make_update_params(f.cfg);
    for (int k = 0; k < kMaxLandmarks; ++k) f.add_landmark(-1.0f * k - 1.0f, 5.0f, 0.01f, 10);
    f.p.seen[7] = 1;  // the only tentative landmark
    Scan s;
    s.count = 1;
    s.obs[0] = Fixture::obs_of(f.p.pose, 3.0f, -2.0f);
    f.run(s);
    CHECK(f.st.map_full_evictions == 1);
    CHECK(f.p.lx[7] == doctest::Approx(3.0f).epsilon(1e-4));
    // Once that one is confirmed too, no slot may be taken: the next new one is dropped.
    f.p.seen[7] = 10;
    s.obs[0] = Fixture::obs_of(f.p.pose, 2.0f, -3.0f);
    f.run(s);
    CHECK(f.st.map_full_drops == 1);
  }
}

TEST_CASE("map full, replace weakest: fewest sightings, then most misses, then lowest slot") {
  Fixture f;
  f.cfg.map_full = MapFullPolicy::kReplaceTentative;
  f.u = make_update_params(f.cfg);
  // Behind the robot (never "expected in view", so misses stay as set here).
  for (int k = 0; k < kMaxLandmarks; ++k) f.add_landmark(-1.0f * k - 1.0f, 5.0f, 0.01f, 10);
  f.p.seen[3] = 2;
  f.p.misses[3] = 1;
  f.p.seen[5] = 1;  // fewest sightings: first victim, though 9 has as few and more misses? no:
  f.p.misses[5] = 0;
  f.p.seen[9] = 1;  // as few sightings as 5 and more misses: the very first victim
  f.p.misses[9] = 2;
  f.p.seen[12] = 1;  // ties with 5 (seen 1, misses 0): 5 goes first, being the lower slot
  f.p.misses[12] = 0;
  Scan s;
  s.count = 4;  // four new poles in one scan, far apart: each needs a slot
  s.obs[0] = Fixture::obs_of(f.p.pose, 3.0f, -2.0f);
  s.obs[1] = Fixture::obs_of(f.p.pose, 3.0f, 2.0f);
  s.obs[2] = Fixture::obs_of(f.p.pose, 5.0f, 0.0f);
  s.obs[3] = Fixture::obs_of(f.p.pose, 2.0f, 0.0f);
  f.run(s);
  CHECK(f.st.map_full_evictions == 4);
  // Order 9, 5, 12, 3; slots written this scan are never evicted by a later observation.
  CHECK(f.p.lx[9] == doctest::Approx(3.0f).epsilon(1e-4));
  CHECK(f.p.ly[9] == doctest::Approx(-2.0f).epsilon(1e-4));
  CHECK(f.p.ly[5] == doctest::Approx(2.0f).epsilon(1e-4));
  CHECK(f.p.lx[12] == doctest::Approx(5.0f).epsilon(1e-4));
  CHECK(f.p.lx[3] == doctest::Approx(2.0f).epsilon(1e-4));
  for (int k = 0; k < kMaxLandmarks; ++k) {
    if (k != 3 && k != 5 && k != 9 && k != 12) CHECK(f.p.lx[k] < 0.0f);
  }
}

TEST_CASE("a landmark claimed by a closer observation sends the other one to its second choice") {
  Fixture f;
  f.add_landmark(4.0f, 0.0f, 0.01f, 5);
  f.add_landmark(4.0f, 0.25f, 0.01f, 5);
  // Both are nearest to landmark 0; observation 1 is the closer, so observation 0 takes
  // landmark 1 (its second choice, still inside the gate).
  f.run(f.two_obs(4.0f, 0.11f, 4.0f, 0.01f));
  REQUIRE(f.p.n == 2);
  CHECK(f.p.seen[0] == 6);
  CHECK(f.p.seen[1] == 6);
  CHECK(f.p.ly[0] > 0.0f);
  CHECK(f.p.ly[0] < 0.011f);
  CHECK(f.p.ly[1] < 0.25f);  // pulled towards 0.11
}

TEST_CASE("a crowd of candidates near the first observations does not starve the later ones") {
  // 17 landmarks within a centimetre and 8 observations on them: 136 gated candidates, more
  // than the table's 128 and more than one evaluation round. Three more observations, each
  // on its own distant landmark, come last and must still find them.
  static_assert(kMaxLandmarks >= 20, "test needs 20 slots");
  Fixture f;
  for (int k = 0; k < 17; ++k) {
    f.add_landmark(5.0f + 0.0005f * static_cast<float>(k), 0.0f, 0.01f, 5);
  }
  f.add_landmark(3.0f, 2.0f, 0.01f, 5);   // 17
  f.add_landmark(3.0f, -2.0f, 0.01f, 5);  // 18
  f.add_landmark(2.0f, 1.0f, 0.01f, 5);   // 19
  Scan s;
  s.count = 11;
  for (int j = 0; j < 8; ++j) {
    s.obs[j] = Fixture::obs_of(f.p.pose, 5.0f, 0.0003f * static_cast<float>(j));
  }
  s.obs[8] = Fixture::obs_of(f.p.pose, 3.01f, 2.0f);
  s.obs[9] = Fixture::obs_of(f.p.pose, 3.0f, -2.01f);
  s.obs[10] = Fixture::obs_of(f.p.pose, 2.0f, 1.01f);
  f.run(s);
  CHECK(f.p.n == 20);
  CHECK(f.p.seen[17] == 6);
  CHECK(f.p.seen[18] == 6);
  CHECK(f.p.seen[19] == 6);
  // In the crowd: no landmark explains two observations, and some explain one.
  int used = 0;
  for (int k = 0; k < 17; ++k) {
    CHECK(f.p.seen[k] <= 6);
    used += f.p.seen[k] - 5;
  }
  CHECK(used >= 4);
  CHECK(used <= 8);
  CHECK(std::isfinite(f.p.log_w));
}

TEST_CASE("more candidates than the pair table holds: bounded, each landmark used once") {
  // 32 observations and 20 landmarks all within a centimetre: 640 candidates.
  Fixture f;
  for (int k = 0; k < kMaxLandmarks; ++k) {
    f.add_landmark(5.0f + 0.0005f * static_cast<float>(k), 0.0f, 0.01f, 5);
  }
  Scan s;
  s.count = kMaxObservations;
  for (int j = 0; j < s.count; ++j) {
    s.obs[j] = Fixture::obs_of(f.p.pose, 5.0f, 0.0003f * static_cast<float>(j));
  }
  f.run(s);
  CHECK(f.p.n == kMaxLandmarks);
  int used = 0;
  for (int k = 0; k < kMaxLandmarks; ++k) {
    CHECK(f.p.seen[k] >= 5);
    CHECK(f.p.seen[k] <= 6);
    used += f.p.seen[k] - 5;
  }
  CHECK(used >= 4);
  CHECK(std::isfinite(f.p.log_w));
}

TEST_CASE("tentative landmarks that stay unseen in view are removed; confirmed ones survive") {
  Fixture f;
  f.add_landmark(3.0f, 0.0f, 0.01f, 1);   // tentative, in view
  f.add_landmark(2.0f, 1.0f, 0.01f, 10);  // confirmed, in view
  f.add_landmark(-3.0f, 0.0f, 0.01f, 1);  // tentative, behind the robot: not expected
  Scan empty;
  empty.count = 0;
  for (int i = 0; i < f.cfg.fastslam.tentative_max_misses; ++i) f.run(empty);
  REQUIRE(f.p.n == 2);
  CHECK(f.p.lx[0] == doctest::Approx(2.0f));
  CHECK(f.p.lx[1] == doctest::Approx(-3.0f));
  CHECK(f.p.misses[0] == f.cfg.fastslam.tentative_max_misses);
  CHECK(f.p.misses[1] == 0);
  for (int i = f.cfg.fastslam.tentative_max_misses; i < f.cfg.fastslam.confirmed_max_misses; ++i) {
    f.run(empty);
  }
  CHECK(f.p.n == 1);  // the confirmed one finally went after confirmed_max_misses
}

TEST_CASE("thesis mode: first landmark within the gate, running mean, new beyond the gate") {
  Fixture f;
  f.cfg.thesis.association_gate_m = 1.0f;
  f.u = make_update_params(f.cfg);
  Scan s;
  s.count = 1;
  s.obs[0] = Fixture::obs_of(f.p.pose, 4.0f, 0.0f);
  f.run(s, Mode::kThesis);
  REQUIRE(f.p.n == 1);
  s.obs[0] = Fixture::obs_of(f.p.pose, 4.2f, 0.3f);
  f.run(s, Mode::kThesis);
  REQUIRE(f.p.n == 1);
  CHECK(f.p.lx[0] == doctest::Approx(4.1f).epsilon(1e-4));  // mean of the two sightings
  CHECK(f.p.ly[0] == doctest::Approx(0.15f).epsilon(1e-3));
  CHECK(f.p.seen[0] == 2);
  s.obs[0] = Fixture::obs_of(f.p.pose, 4.0f, 1.5f);  // 1.35 m away: beyond the gate
  f.run(s, Mode::kThesis);
  CHECK(f.p.n == 2);
}

TEST_CASE("thesis mode: weight follows the arccos/range Gaussian of the text") {
  Fixture f;
  f.add_landmark(4.0f, 0.0f, 0.0f, 5);
  Scan s;
  s.count = 1;
  s.obs[0].range_m = 4.2f;
  s.obs[0].bearing_rad = 0.05f;
  f.run(s, Mode::kThesis);
  const double sa = f.cfg.thesis.weight_sigma_bearing_rad;
  const double sr = f.cfg.thesis.weight_sigma_range_m;
  const double da = std::acos(std::cos(0.0) * std::cos(0.05) + std::sin(0.0) * std::sin(0.05));
  const double expected = std::log(
      std::exp(-0.5 * (da / sa) * (da / sa)) / (sa * std::sqrt(2 * poleslam::units::kPi)) *
      std::exp(-0.5 * (0.2 / sr) * (0.2 / sr)) / (sr * std::sqrt(2 * poleslam::units::kPi)));
  CHECK(f.p.log_w == doctest::Approx(expected).epsilon(1e-4));
}

TEST_CASE("thesis pruning: rarely seen landmarks unseen for long are removed") {
  Fixture f;
  f.cfg.thesis.prune_min_seen = 3;
  f.cfg.thesis.prune_after_steps = 5;
  f.u = make_update_params(f.cfg);
  Scan s;
  s.count = 1;
  s.obs[0] = Fixture::obs_of(f.p.pose, 4.0f, 0.0f);
  f.run(s, Mode::kThesis);  // seen once at scan 1
  Scan empty;
  empty.count = 0;
  for (int i = 0; i < 5; ++i) f.run(empty, Mode::kThesis);  // scans 2..6: 5 since
  CHECK(f.p.n == 1);
  f.run(empty, Mode::kThesis);  // 6 scans since: > 5
  CHECK(f.p.n == 0);
}

namespace {

// One particle and scan of the table comparison below: n landmarks scattered over `spread_m`
// around (4, 0), some confirmed, and `count` observations of them (or of nothing nearby), some
// with known ids.
struct TableCase {
  Particle p{};
  Scan scan;
};

TableCase make_table_case(std::mt19937* rng, int32_t n, int32_t count, float spread_m,
                          bool known_ids) {
  std::uniform_real_distribution<float> uni(-1.0f, 1.0f);
  TableCase c;
  particle_reset(&c.p, Pose2{0.1f * uni(*rng), 0.1f * uni(*rng), 0.2f * uni(*rng)});
  for (int32_t k = 0; k < n; ++k) {
    const float var = 0.002f + 0.02f * (uni(*rng) + 1.0f);
    particle_set_landmark(&c.p, k, 4.0f + spread_m * uni(*rng), spread_m * uni(*rng), var,
                          0.3f * var * uni(*rng), var, 0, known_ids ? k : -1,
                          static_cast<uint32_t>(k));
    c.p.seen[k] = 1 + static_cast<int32_t>(4.0f * (uni(*rng) + 1.0f));
    c.p.n = k + 1;
  }
  c.scan.count = count;
  for (int32_t j = 0; j < count; ++j) {
    const int32_t k = n > 0 ? static_cast<int32_t>((uni(*rng) + 1.0f) * 0.5f * n) % n : 0;
    const bool clutter = n == 0 || uni(*rng) > 0.7f;
    const float x = clutter ? 4.0f + 3.0f * uni(*rng) : c.p.lx[k] + 0.1f * uni(*rng);
    const float y = clutter ? 3.0f * uni(*rng) : c.p.ly[k] + 0.1f * uni(*rng);
    c.scan.obs[j].range_m = std::hypot(x, y);
    c.scan.obs[j].bearing_rad = std::atan2(y, x);
    c.scan.obs[j].known_id = known_ids && !clutter ? k : -1;
  }
  return c;
}

// Slot k's fields between a Particle and a staged record (either way): the per-landmark arrays
// a SplitParticle leaves in the store, and with `covariances` the ones a MeansParticle also does.
template <typename To, typename From>
void copy_slots(To& to, const From& from, bool covariances) {
  for (int32_t k = 0; k < kMaxLandmarks; ++k) {
    if (covariances) {
      to.pxx[k] = from.pxx[k];
      to.pxy[k] = from.pxy[k];
      to.pyy[k] = from.pyy[k];
    }
    to.misses[k] = from.misses[k];
    to.last_seen[k] = from.last_seen[k];
    to.id[k] = from.id[k];
    to.uid[k] = from.uid[k];
  }
}

// The staged records of p: a SplitParticle (the record's words copied, misses / last_seen / id /
// uid in columns of kPitch elements per slot, as the CUDA store keeps them) or a MeansParticle
// (the covariances in columns too), and back.
struct SplitStore {
  static constexpr int64_t kPitch = 3;
  float pxx[kMaxLandmarks * kPitch] = {};
  float pxy[kMaxLandmarks * kPitch] = {};
  float pyy[kMaxLandmarks * kPitch] = {};
  int32_t misses[kMaxLandmarks * kPitch] = {};
  uint32_t last_seen[kMaxLandmarks * kPitch] = {};
  int32_t id[kMaxLandmarks * kPitch] = {};
  uint32_t uid[kMaxLandmarks * kPitch] = {};
  template <typename Q>
  void attach(Q* q) {  // (+1: no column starts at its array's start)
    q->misses = StridedSlots<int32_t>{misses + 1, kPitch};
    q->last_seen = StridedSlots<uint32_t>{last_seen + 1, kPitch};
    q->id = StridedSlots<int32_t>{id + 1, kPitch};
    q->uid = StridedSlots<uint32_t>{uid + 1, kPitch};
  }
  SplitParticle split(const Particle& p) {
    SplitParticle q;
    std::memcpy(static_cast<void*>(&q), &p, offsetof(Particle, misses));
    attach(&q);
    copy_slots(q, p, false);
    return q;
  }
  MeansParticle means(const Particle& p) {
    MeansParticle q;
    std::memcpy(static_cast<void*>(&q), &p, offsetof(Particle, pxx));
    std::memcpy(q.seen, p.seen, sizeof(p.seen));
    q.pxx = StridedSlots<float>{pxx + 1, kPitch};
    q.pxy = StridedSlots<float>{pxy + 1, kPitch};
    q.pyy = StridedSlots<float>{pyy + 1, kPitch};
    attach(&q);
    copy_slots(q, p, true);
    return q;
  }
  static Particle join(const SplitParticle& q, const Particle& like) {
    Particle p = like;
    std::memcpy(static_cast<void*>(&p), &q, offsetof(Particle, misses));
    copy_slots(p, q, false);
    return p;
  }
  static Particle join(const MeansParticle& q, const Particle& like) {
    Particle p = like;
    std::memcpy(static_cast<void*>(&p), &q, offsetof(Particle, pxx));
    std::memcpy(p.seen, q.seen, sizeof(p.seen));
    copy_slots(p, q, true);
    return p;
  }
};

}  // namespace

TEST_CASE(
    "the GPU's pair table (one candidate at a time) and staged records (Split-, MeansParticle) "
    "give the "
    "CPU's update to the bit") {
  // LeanPairTable evaluates and gates each candidate as it is found; PairTable in batches of up
  // to kPairSlots (the CPU's vector loops). Crowds of landmarks around every observation fill
  // the batch table several times and overflow an observation's kPairsPerObservation rows.
  std::mt19937 rng(20261225u);
  FilterConfig cfg;
  int32_t cases = 0;
  int32_t differ = 0;
  for (const bool fs2 : {false, true}) {
    for (const bool residuals : {false, true}) {
      cfg.fastslam.noise_adapt_scans = residuals ? 50.0f : 0.0f;
      for (const float spread : {0.05f, 0.3f, 1.5f}) {
        for (const float sigma : {0.02f, 0.3f}) {
          cfg.sensor.sigma_range_m = sigma;
          cfg.sensor.sigma_bearing_rad = sigma / 10.0f;
          const UpdateParams u = make_update_params(cfg);
          for (int32_t rep = 0; rep < 6; ++rep) {
            const int32_t n = rep == 0 ? 0 : (rep == 1 ? kMaxLandmarks : 3 + rep * 3);
            const int32_t count = rep == 1 ? kMaxObservations : 1 + rep * 5;
            TableCase tc = make_table_case(&rng, n, count, spread, rep == 5);
            ScanContext sc;
            make_scan_context(tc.scan, cfg.sensor, 7, &sc);
            sc.rng_seed = 11u;
            sc.rng_step = 3u;
            const float q[6] = {0.004f, 0.0005f, 0.0002f, 0.003f, 0.0001f, 0.0009f};
            for (int32_t w = 0; w < 6; ++w) sc.motion_cov[w] = q[w];
            Particle a = tc.p;
            Particle b = tc.p;
            SplitStore store;  // the GPU's staged record: a SplitParticle
            SplitParticle sp = store.split(tc.p);
            SplitStore store2;
            MeansParticle mp = store2.means(tc.p);
            ParticleUpdateStats sa{};
            ParticleUpdateStats sb{};
            ParticleUpdateStats sq{};
            ParticleUpdateStats sm{};
            if (fs2) {
              fastslam2_update_particle<PairTable>(&a, sc, u, 5u, &sa);
              fastslam2_update_particle<LeanPairTable>(&b, sc, u, 5u, &sb);
              fastslam2_update_particle<LeanPairTable>(&sp, sc, u, 5u, &sq);
              fastslam2_update_particle<LeanPairTable>(&mp, sc, u, 5u, &sm);
            } else {
              fastslam1_update_particle<PairTable>(&a, sc, u, &sa);
              fastslam1_update_particle<LeanPairTable>(&b, sc, u, &sb);
              fastslam1_update_particle<LeanPairTable>(&sp, sc, u, &sq);
              fastslam1_update_particle<LeanPairTable>(&mp, sc, u, &sm);
            }
            ++cases;
            const Particle joined = store.join(sp, tc.p);
            const Particle joined_means = store2.join(mp, tc.p);
            const bool same = std::memcmp(&a, &b, sizeof(Particle)) == 0 &&
                              std::memcmp(&sa, &sb, sizeof(ParticleUpdateStats)) == 0 &&
                              std::memcmp(&a, &joined, sizeof(Particle)) == 0 &&
                              std::memcmp(&sa, &sq, sizeof(ParticleUpdateStats)) == 0 &&
                              std::memcmp(&a, &joined_means, sizeof(Particle)) == 0 &&
                              std::memcmp(&sa, &sm, sizeof(ParticleUpdateStats)) == 0;
            if (!same) {
              ++differ;
              MESSAGE("differ: fs2 ", fs2, " residuals ", residuals, " spread ", spread, " sigma ",
                      sigma, " rep ", rep, " log_w ", a.log_w, " vs ", b.log_w);
            }
            // The case did something: the weight moved or the map changed.
            CHECK((a.log_w != tc.p.log_w || a.n != tc.p.n || n == 0));
          }
        }
      }
    }
  }
  CHECK(cases == 144);
  CHECK(differ == 0);
}
