// estimator::Localizer: tracking and global localisation on a fixed map larger than a SLAM
// particle's 20 slots, with a mounted scanner, clutter and misses; the grid index against a full
// scan of the map; determinism over thread counts; refused maps and inputs.
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "estimator/localizer.hpp"
#include "estimator/step_setup.hpp"
#include "fakes/loc_drive.hpp"
#include "fakes/synthetic_world.hpp"

using namespace poleslam;
using namespace poleslam::estimator;
using namespace poleslam::test;  // the localiser's test world (fakes/loc_drive.hpp)

namespace {

double pos_err(const Estimate& e, const Step& s) {
  return std::hypot(e.pose.x_m - s.x, e.pose.y_m - s.y);
}

struct Track {
  double rmse_m = 0.0;
  double worst_m = 0.0;
};

Track run(Localizer* f, const std::vector<Step>& data, size_t skip = 0) {
  double sum = 0.0;
  Track t;
  size_t n = 0;
  for (size_t i = 0; i < data.size(); ++i) {
    REQUIRE(f->predict(data[i].wheels) == Status::kOk);
    REQUIRE(f->update(data[i].scan) == Status::kOk);
    if (i < skip) continue;
    const double e = pos_err(f->estimate(), data[i]);
    sum += e * e;
    t.worst_m = e > t.worst_m ? e : t.worst_m;
    ++n;
  }
  t.rmse_m = n > 0 ? std::sqrt(sum / n) : 0.0;
  return t;
}

}  // namespace

TEST_CASE("localizer: tracks on a 100-pole map with a mounted scanner") {
  const auto map = grid_map(10, 3.0, 1, 0.6);
  Drive d;
  for (uint64_t seed : {1u, 2u, 3u}) {
    const auto data = drive(d, map, 600, seed);
    // The start is the pose just before the first step (the bottom of the circle).
    Step start = start_of(d);
    start.theta = 0.0;
    Localizer f;
    FilterConfig c = config_for(d, start, 500);
    c.seed = seed;
    REQUIRE(f.init(c) == Status::kOk);
    REQUIRE(f.set_map(map.data(), static_cast<int32_t>(map.size())) == Status::kOk);
    CHECK(f.state().map_poles == 100);
    CHECK(f.site_map().count() == 100);
    const Track t = run(&f, data);
    INFO("seed " << seed << " rmse " << t.rmse_m << " worst " << t.worst_m);
    CHECK(t.rmse_m < 0.03);
    CHECK(t.worst_m < 0.10);
    CHECK(f.state().converged);
    // Nearly every observation of a clean scan matched a pole.
    const auto& k = f.localizer_stats();
    CHECK(k.matched_observations > 0.98 * static_cast<double>(k.observations));
  }
}

TEST_CASE("localizer: a wrong mount is worse than the right one (the mount applies)") {
  const auto map = grid_map(10, 3.0, 1, 0.6);
  Drive d;
  const auto data = drive(d, map, 400, 5);
  const Step start = start_of(d);
  Localizer right, wrong;
  FilterConfig c = config_for(d, start, 300);
  REQUIRE(right.init(c) == Status::kOk);
  c.sensor.mount_x_m = 0.0f;
  c.sensor.mount_y_m = 0.0f;
  c.sensor.mount_yaw_rad = 0.0f;
  REQUIRE(wrong.init(c) == Status::kOk);
  REQUIRE(right.set_map(map.data(), 100) == Status::kOk);
  REQUIRE(wrong.set_map(map.data(), 100) == Status::kOk);
  const Track a = run(&right, data);
  const Track b = run(&wrong, data);
  INFO("right mount " << a.rmse_m << " wrong " << b.rmse_m);
  CHECK(a.rmse_m < 0.03);
  CHECK(b.rmse_m > 2.0 * a.rmse_m);
}

TEST_CASE("localizer: clutter and missed poles do not break tracking") {
  const auto map = grid_map(10, 3.0, 2, 0.6);
  Drive d;
  d.miss_prob = 0.3;
  d.clutter_per_scan = 3;
  const auto data = drive(d, map, 600, 11);
  const Step start = start_of(d);
  Localizer f;
  REQUIRE(f.init(config_for(d, start, 500)) == Status::kOk);
  REQUIRE(f.set_map(map.data(), static_cast<int32_t>(map.size())) == Status::kOk);
  const Track t = run(&f, data);
  const auto& k = f.localizer_stats();
  INFO("rmse " << t.rmse_m << " worst " << t.worst_m << " outliers " << k.outlier_observations
               << " / " << k.observations);
  CHECK(t.rmse_m < 0.04);
  CHECK(t.worst_m < 0.15);
  // The clutter shows as the best particle's outliers: about 3 per scan.
  CHECK(k.outlier_observations > 2.5 * data.size());
  CHECK(k.outlier_observations < 4.0 * data.size());
}

TEST_CASE("localizer: global localisation from an unknown start converges on the truth") {
  const auto map = grid_map(6, 4.0, 3, 2.5);  // 36 poles, irregular enough to be unambiguous
  Drive d;
  d.cx = 10.0;
  d.cy = 10.0;
  d.radius = 5.0;
  d.mount_x = d.mount_y = d.mount_yaw = 0.0;
  for (uint64_t seed : {1u, 2u, 3u}) {
    const auto data = drive(d, map, 300, seed);
    Step start{};
    Localizer f;
    FilterConfig c = config_for(d, start, 20000);
    c.seed = seed;
    c.localisation.global_start = true;
    REQUIRE(f.init(c) == Status::kOk);
    REQUIRE(f.set_map(map.data(), static_cast<int32_t>(map.size())) == Status::kOk);
    CHECK(f.state().global);
    CHECK_FALSE(f.state().converged);
    int converged_at = -1;
    for (size_t i = 0; i < data.size(); ++i) {
      REQUIRE(f.predict(data[i].wheels) == Status::kOk);
      REQUIRE(f.update(data[i].scan) == Status::kOk);
      if (converged_at < 0 && f.state().converged) converged_at = static_cast<int>(i);
    }
    INFO("seed " << seed << " converged at scan " << converged_at << ", final error "
                 << pos_err(f.estimate(), data.back()));
    REQUIRE(converged_at >= 0);
    CHECK(converged_at < 100);
    CHECK(f.state().ever_converged);
    CHECK(f.state().updates_to_converge == converged_at + 1);
    // On the truth, not merely tight: the error of a wrong place would be metres.
    CHECK(pos_err(f.estimate(), data.back()) < 0.10);
  }
}

TEST_CASE("localizer: the grid finds the pole a full scan of the map finds") {
  const auto map = grid_map(12, 2.0, 4, 1.5);
  FilterConfig c;
  c.particles = 1;
  Localizer f;
  REQUIRE(f.init(c) == Status::kOk);
  REQUIRE(f.set_map(map.data(), static_cast<int32_t>(map.size())) == Status::kOk);
  // The view the filter weighs against, rebuilt from its own map (site_map is in input order,
  // the grid sorted by cell): compare nearest distances, not indices.
  test::TestRng rng(9);
  int checked = 0, found = 0;
  for (int k = 0; k < 2000; ++k) {
    const float wx = static_cast<float>(-3.0 + 28.0 * rng.uniform());
    const float wy = static_cast<float>(-3.0 + 28.0 * rng.uniform());
    const float var = static_cast<float>(0.0004 + 0.05 * rng.uniform());
    const float gate = 9.2f;
    // Brute force over the input map.
    float best = gate;
    for (const SiteLandmark& l : map) {
      const float ex = wx - l.x_m, ey = wy - l.y_m;
      const float sxx = var + l.cov_xx, syy = var + l.cov_yy;
      const float d2 = (syy * ex * ex + sxx * ey * ey) / (sxx * syy);
      best = d2 < best ? d2 : best;
    }
    // The filter's: one observation at range 0 straight ahead of a scanner placed at (wx, wy).
    int32_t pole = -1;
    const float got = loc_nearest_pole(f.map_view(), wx, wy, var, 0.0f, var, gate, &pole);
    ++checked;
    found += pole >= 0;
    CHECK(got == doctest::Approx(best).epsilon(1e-5));
  }
  CHECK(checked == 2000);
  CHECK(found > 100);  // the test met poles, not only empty space
}

TEST_CASE("localizer: bit-identical for 1 and 3 threads, and for the same seed twice") {
  const auto map = grid_map(10, 3.0, 5, 0.6);
  Drive d;
  d.clutter_per_scan = 1;
  const auto data = drive(d, map, 200, 4);
  const Step start = start_of(d);
  std::vector<std::vector<LocParticle>> clouds;
  std::vector<Estimate> ests;
  for (int threads : {1, 3, 3}) {
    Localizer f;
    FilterConfig c = config_for(d, start, 3000);  // several reduction blocks
    c.threads = threads;
    REQUIRE(f.init(c) == Status::kOk);
    REQUIRE(f.set_map(map.data(), static_cast<int32_t>(map.size())) == Status::kOk);
    (void)run(&f, data);
    clouds.emplace_back(f.particles(), f.particles() + f.particle_count());
    ests.push_back(f.estimate());
    CHECK(f.stats().resamples > 0);
  }
  for (size_t k = 1; k < clouds.size(); ++k) {
    CHECK(std::memcmp(clouds[0].data(), clouds[k].data(), clouds[0].size() * sizeof(LocParticle)) ==
          0);
    CHECK(std::memcmp(&ests[0].pose, &ests[k].pose, sizeof(Pose2)) == 0);
    CHECK(std::memcmp(ests[0].cov, ests[k].cov, sizeof ests[0].cov) == 0);
  }
}

TEST_CASE("localizer: bad maps and bad inputs are refused with a status and counted") {
  FilterConfig c;
  c.particles = 64;
  c.localisation.map_capacity = 50;
  Localizer f;
  auto map = grid_map(5, 3.0, 6, 0.0);  // 25 poles
  CHECK(f.set_map(map.data(), 25) == Status::kNotInitialized);
  CHECK(f.update(Scan{}) == Status::kNotInitialized);
  REQUIRE(f.init(c) == Status::kOk);
  CHECK(f.reset_global() == Status::kInvalidArgument);  // no map yet
  REQUIRE(f.set_map(map.data(), 25) == Status::kOk);

  // A NaN pole, a negative variance, more poles than the capacity: refused, the map kept.
  auto bad = map;
  bad[7].x_m = std::nanf("");
  CHECK(f.set_map(bad.data(), 25) == Status::kInvalidArgument);
  bad = map;
  bad[3].cov_yy = -1.0f;
  CHECK(f.set_map(bad.data(), 25) == Status::kInvalidArgument);
  const auto big = grid_map(8, 3.0, 6, 0.0);  // 64 > 50
  CHECK(f.set_map(big.data(), 64) == Status::kCapacity);
  CHECK(f.set_map(nullptr, 3) == Status::kInvalidArgument);
  CHECK(f.localizer_stats().rejected_maps == 4);
  CHECK(f.state().map_poles == 25);
  CHECK(f.site_map().count() == 25);

  // NaN and absurd inputs: refused, counted, the estimate untouched.
  const Estimate before = f.estimate();
  WheelInput w;
  w.left_rad = std::nanf("");
  CHECK(f.predict(w) == Status::kInvalidArgument);
  TwistInput t;
  t.dt_s = -1.0f;
  CHECK(f.predict(t) == Status::kInvalidArgument);
  Scan s;
  s.count = -1;
  CHECK(f.update(s) == Status::kInvalidArgument);
  CHECK(f.stats().rejected_inputs == 3);
  CHECK(std::memcmp(&before.pose, &f.estimate().pose, sizeof(Pose2)) == 0);
  // NaN observations are skipped and counted; the rest of the scan is used.
  s.count = 3;
  s.obs[0] = Observation{std::nanf(""), 0.1f, -1};
  s.obs[1] = Observation{2.0f, std::nanf(""), -1};
  s.obs[2] = Observation{3.0f, 0.2f, -1};
  CHECK(f.update(s) == Status::kOk);
  CHECK(f.stats().rejected_observations == 2);
  CHECK(f.localizer_stats().observations == 1);
  // A NaN setting is refused at init.
  Localizer g;
  FilterConfig nan_cfg = c;
  nan_cfg.localisation.outlier_log_likelihood = std::nanf("");
  CHECK(g.init(nan_cfg) == Status::kInvalidArgument);
  CHECK(f.reset(Pose2{std::nanf(""), 0.0f, 0.0f}) == Status::kInvalidArgument);
}

TEST_CASE("localizer: an observation explains a pole by -d2/2, clutter costs exactly the floor") {
  std::vector<SiteLandmark> map(2);
  map[0].x_m = 3.0f;
  map[0].y_m = 0.0f;
  map[1].x_m = 0.0f;
  map[1].y_m = 4.0f;
  map[0].cov_xx = map[0].cov_yy = map[1].cov_xx = map[1].cov_yy = 1e-4f;
  FilterConfig c;
  c.particles = 1;
  c.sensor.sigma_range_m = 0.02f;
  c.sensor.sigma_bearing_rad = 0.005f;
  c.localisation.outlier_log_likelihood = -3.0f;
  Localizer f;
  REQUIRE(f.init(c) == Status::kOk);
  REQUIRE(f.set_map(map.data(), 2) == Status::kOk);
  // A robot at the origin heading +x: pole 0 at range 3 ahead, 2 cm long (d2 = 1 in range
  // alone, with the pole's variance added); a stray reflector at (1, -2): no pole near it.
  Scan s;
  s.count = 2;
  s.obs[0] = Observation{3.02f, 0.0f, -1};
  s.obs[1] = Observation{std::hypot(1.0f, 2.0f), std::atan2(-2.0f, 1.0f), -1};
  ScanContext sc;
  REQUIRE(make_scan_context(s, c.sensor, 1, &sc) == 0);
  LocScan ls;
  loc_scan_from_context(sc, c.sensor.sigma_range_m, c.sensor.sigma_range_rel,
                        c.sensor.sigma_bearing_rad, &ls);
  const UpdateParams u = make_update_params(c);
  LocWeighParams w{};
  w.outlier_ll = -3.0f;
  w.gate_d2 = 6.0f;
  int32_t matched = -1;
  const float ll = loc_scan_log_likelihood(Pose2{}, ls, f.map_view(), u, w, &matched);
  const double d2 = 0.02 * 0.02 / (0.02 * 0.02 + 1e-4);
  CHECK(matched == 1);
  CHECK(ll == doctest::Approx(-0.5 * d2 - 3.0).epsilon(1e-4));
}

TEST_CASE(
    "localizer: a lost global start relocalises (kidnapped robot), a tracking start does not") {
  const auto map = grid_map(6, 4.0, 3, 2.5);
  Drive a;
  a.cx = 10.0;
  a.cy = 10.0;
  a.radius = 5.0;
  a.mount_x = a.mount_y = a.mount_yaw = 0.0;
  Drive b = a;
  b.cx = 8.0;
  b.cy = 12.0;
  b.radius = 3.0;
  const auto da = drive(a, map, 100, 1);
  const auto db = drive(b, map, 250, 2);
  for (bool global : {true, false}) {
    Step start{};
    start.x = a.cx;
    start.y = a.cy - a.radius;
    Localizer f;
    FilterConfig c = config_for(a, start, global ? 20000 : 2000);
    c.localisation.global_start = global;
    c.localisation.relocalise_after_scans = 10;
    REQUIRE(f.init(c) == Status::kOk);
    REQUIRE(f.set_map(map.data(), static_cast<int32_t>(map.size())) == Status::kOk);
    (void)run(&f, da);
    REQUIRE(f.state().converged);
    // Carried off to another circle: the scans stop fitting the cloud.
    (void)run(&f, db);
    INFO("global " << global << ": relocalisations " << f.localizer_stats().relocalisations
                   << ", final error " << pos_err(f.estimate(), db.back()));
    if (global) {
      CHECK(f.localizer_stats().relocalisations >= 1);
      CHECK(f.state().converged);
      CHECK(pos_err(f.estimate(), db.back()) < 0.10);
    } else {
      CHECK(f.localizer_stats().relocalisations == 0);
      CHECK_FALSE(f.state().converged);
    }
  }
}

namespace {

/// A weigher on the host that copies the map as a device weigher must (the Localizer's arrays
/// are not its to keep) and counts its calls; `fail_at`: the weigh call (1-based) that fails.
class CountingWeigher final : public LocWeigher {
 public:
  explicit CountingWeigher(int fail_at = 0) : fail_at_(fail_at) {}
  Status init(int32_t particles, int32_t poles, int32_t cells) override {
    particles_ = particles;
    x_.resize(static_cast<size_t>(poles > 0 ? poles : 1));
    y_ = pxx_ = pxy_ = pyy_ = x_;
    cells_.resize(static_cast<size_t>(cells) + 1);
    return Status::kOk;
  }
  Status set_map(const LocMapView& m) override {
    ++maps;
    if (m.count > static_cast<int32_t>(x_.size()) ||
        m.nx * m.ny + 1 > static_cast<int32_t>(cells_.size())) {
      return Status::kCapacity;
    }
    for (int32_t i = 0; i < m.count; ++i) {
      x_[i] = m.x_m[i];
      y_[i] = m.y_m[i];
      pxx_[i] = m.pxx[i];
      pxy_[i] = m.pxy[i];
      pyy_[i] = m.pyy[i];
    }
    for (int32_t c = 0; c <= m.nx * m.ny; ++c) cells_[c] = m.cell_start[c];
    map_ = loc_map_on(m, x_.data(), y_.data(), pxx_.data(), pxy_.data(), pyy_.data(),
                      cells_.data());
    return Status::kOk;
  }
  Status weigh(const LocParticle* p, int32_t m, const LocScan& sc, const UpdateParams& u,
               const LocWeighParams& w, float* ll, int32_t* matched) override {
    ++calls;
    if (m > particles_) return Status::kInvalidArgument;
    if (fail_at_ > 0 && calls == fail_at_) return Status::kBackendError;
    for (int32_t i = 0; i < m; ++i) {
      ll[i] = loc_scan_log_likelihood(p[i].pose, sc, map_, u, w, &matched[i]);
    }
    return Status::kOk;
  }
  const char* backend_name() const override { return "counting"; }
  const char* last_error() const override {
    return fail_at_ > 0 && calls >= fail_at_ ? "the test failed it" : "";
  }
  int calls = 0;
  int maps = 0;

 private:
  int fail_at_;
  int32_t particles_ = 0;
  std::vector<float> x_, y_, pxx_, pxy_, pyy_;
  std::vector<int32_t> cells_;
  LocMapView map_{};
};

}  // namespace

TEST_CASE("localizer: an injected weigher gives the worker pool's results, bit for bit") {
  const auto map = grid_map(10, 3.0, 5, 0.6);
  Drive d;
  d.clutter_per_scan = 1;
  d.miss_prob = 0.1;
  const auto data = drive(d, map, 150, 6);
  const Step start = start_of(d);
  FilterConfig c = config_for(d, start, 3000);
  c.threads = 2;
  Localizer cpu;
  auto owned = std::make_unique<CountingWeigher>();
  CountingWeigher* counting = owned.get();
  Localizer injected(std::move(owned));
  for (Localizer* f : {&cpu, &injected}) {
    REQUIRE(f->init(c) == Status::kOk);
    REQUIRE(f->set_map(map.data(), static_cast<int32_t>(map.size())) == Status::kOk);
  }
  CHECK(std::string(injected.backend_name()) == "counting");
  CHECK(std::string(cpu.backend_name()) == "cpu");
  CHECK(counting->maps == 2);  // the empty map at init, then this one
  for (size_t i = 0; i < data.size(); ++i) {
    for (Localizer* f : {&cpu, &injected}) {
      REQUIRE(f->predict(data[i].wheels) == Status::kOk);
      REQUIRE(f->update(data[i].scan) == Status::kOk);
    }
    REQUIRE(std::memcmp(cpu.particles(), injected.particles(),
                        sizeof(LocParticle) * static_cast<size_t>(c.particles)) == 0);
    REQUIRE(std::memcmp(&cpu.estimate().pose, &injected.estimate().pose, sizeof(Pose2)) == 0);
    REQUIRE(cpu.state().matched_last == injected.state().matched_last);
  }
  CHECK(counting->calls == static_cast<int>(data.size()));
  CHECK(cpu.stats().resamples > 0);
  CHECK(cpu.stats().resamples == injected.stats().resamples);
}

TEST_CASE("localizer: a failing weigher fails the update and leaves the cloud as it was") {
  const auto map = grid_map(8, 3.0, 7, 0.6);
  Drive d;
  const auto data = drive(d, map, 20, 2);
  const Step start = start_of(d);
  Localizer f(std::make_unique<CountingWeigher>(5));
  REQUIRE(f.init(config_for(d, start, 500)) == Status::kOk);
  REQUIRE(f.set_map(map.data(), static_cast<int32_t>(map.size())) == Status::kOk);
  for (size_t i = 0; i < 4; ++i) {
    REQUIRE(f.predict(data[i].wheels) == Status::kOk);
    REQUIRE(f.update(data[i].scan) == Status::kOk);
  }
  CHECK(std::string(f.weigher_error()).empty());
  REQUIRE(f.predict(data[4].wheels) == Status::kOk);
  const Pose2 before = f.estimate().pose;
  const std::vector<LocParticle> cloud(f.particles(), f.particles() + f.particle_count());
  const uint64_t updates = f.stats().updates;
  CHECK(f.update(data[4].scan) == Status::kBackendError);
  CHECK(std::memcmp(cloud.data(), f.particles(), sizeof(LocParticle) * cloud.size()) == 0);
  CHECK(std::memcmp(&before, &f.estimate().pose, sizeof(Pose2)) == 0);
  CHECK(f.stats().updates == updates);
  CHECK(f.stats().rejected_inputs == 1);
  CHECK(std::string(f.weigher_error()) == "the test failed it");
  // The next scan goes through again.
  REQUIRE(f.predict(data[5].wheels) == Status::kOk);
  CHECK(f.update(data[5].scan) == Status::kOk);
}
