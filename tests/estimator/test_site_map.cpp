// The site map's merge rules (estimator/site_map.hpp): which archived pole a newly confirmed
// landmark is, by uid, by known id, or by distance.
#include <doctest/doctest.h>

#include "estimator/config.hpp"
#include "estimator/site_map.hpp"
#include "estimator/step_setup.hpp"

namespace est = poleslam::estimator;

namespace {

est::MapLandmark pole(float x, float y, uint32_t uid, int32_t id = -1) {
  est::MapLandmark l;
  l.x_m = x;
  l.y_m = y;
  l.cov_xx = l.cov_yy = 0.01f;
  l.seen_count = 5;
  l.id = id;
  l.uid = uid;
  return l;
}

// The scanner far from every pole used below: nothing is "expected in view", so no entry counts
// a miss and the merges alone decide the content.
const est::SensorPose kAway{1000.0f, 1000.0f, 1.0f, 0.0f};

struct Fixture {
  est::SiteMap site;
  est::UpdateParams u = est::make_update_params(est::FilterConfig{});
  Fixture() { REQUIRE(site.init(16) == est::Status::kOk); }
  void merge(const est::MapLandmark* m, int32_t n, uint32_t scan) {
    site.merge(m, n, kAway, u, 0.4f, scan);
  }
};

}  // namespace

TEST_CASE("site map: a known id names the pole however far the particle drifted") {
  Fixture f;
  const est::MapLandmark first = pole(10.0f, 0.0f, 1, 7);
  f.merge(&first, 1, 1);
  // The same pole (id 7), mapped again by a line of particles under another uid, 4 m away
  // after drift: it takes the entry over instead of archiving a second pole.
  const est::MapLandmark again = pole(14.0f, 0.0f, 2, 7);
  f.merge(&again, 1, 2);
  CHECK(f.site.count() == 1);
  CHECK(f.site.stats().takeovers == 1);
  CHECK(f.site.at(0).uid == 2);
  CHECK(f.site.at(0).x_m == doctest::Approx(14.0f));
}

TEST_CASE("site map: a pole with another known id is another pole, however near") {
  Fixture f;
  const est::MapLandmark a = pole(10.0f, 0.0f, 1, 7);
  f.merge(&a, 1, 1);
  const est::MapLandmark b = pole(10.2f, 0.0f, 2, 8);  // within same_pole_m, other id
  f.merge(&b, 1, 2);
  CHECK(f.site.count() == 2);
  CHECK(f.site.stats().takeovers == 0);
  CHECK(f.site.stats().inserted == 2);
}

TEST_CASE("site map: without ids, distance decides (within same_pole_m only)") {
  Fixture f;
  const est::MapLandmark a = pole(10.0f, 0.0f, 1);
  f.merge(&a, 1, 1);
  const est::MapLandmark near = pole(10.3f, 0.0f, 2);  // 0.3 m: the same pole
  f.merge(&near, 1, 2);
  CHECK(f.site.count() == 1);
  CHECK(f.site.stats().takeovers == 1);
  const est::MapLandmark far = pole(11.0f, 0.0f, 3);  // 0.7 m from the entry: a new pole
  f.merge(&far, 1, 3);
  CHECK(f.site.count() == 2);
  // An entry the particle still carries is never taken over, even by a nearer new uid.
  const est::MapLandmark both[2] = {pole(10.3f, 0.0f, 2), pole(10.35f, 0.0f, 4)};
  f.merge(both, 2, 4);
  CHECK(f.site.count() == 3);
}
