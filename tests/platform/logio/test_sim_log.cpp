// The simulator's run written as a log and read back: same motion, truth and scans.
#include <doctest/doctest.h>

#include <sstream>
#include <vector>

#include "estimator/reflector_extraction.hpp"
#include "logio/log.hpp"
#include "platform/sim/sim_scan_view.hpp"
#include "sim/simulator.hpp"

using namespace poleslam;

TEST_CASE("a simulated run round-trips through the log") {
  const sim::WorldConfig w = sim::default_world();
  sim::Simulator s(w, 4);
  std::ostringstream os;
  logio::LogWriter lw(&os);
  lw.meta("world", w.name);
  for (const sim::Pole& p : w.poles) lw.landmark(p.id, p.centre.x_m, p.centre.y_m);
  estimator::ReflectorConfig rc;
  test::SimScanView masks;
  std::vector<sim::SimTick> ticks;
  std::vector<estimator::Scan> scans;
  sim::SimTick t;
  for (int k = 0; k < 1500 && s.next(&t); ++k) {
    ticks.push_back(t);
    const double ts = logio::us_to_seconds(t.stamp_us);
    lw.odom(ts, t.left_increment_rad, t.right_increment_rad);
    lw.truth(ts, t.truth_x_m, t.truth_y_m, t.truth_theta_rad);
    if (t.has_scan) {
      estimator::Scan sc;
      REQUIRE(estimator::extract_reflectors(masks.view_of(s.scan()), rc, &sc, nullptr) ==
              estimator::Status::kOk);
      lw.scan(sc);
      scans.push_back(sc);
    }
  }
  REQUIRE(lw.ok());
  std::istringstream in(os.str());
  logio::LogReader r;
  r.open_stream(&in, "sim.log");
  logio::Record rec;
  std::string err;
  size_t odom = 0, truth = 0, scan = 0, landmarks = 0;
  logio::ReadStatus st;
  while ((st = r.next(&rec, &err)) == logio::ReadStatus::kRecord) {
    switch (rec.type) {
      case logio::RecordType::kOdom:
        REQUIRE(odom < ticks.size());
        CHECK(logio::seconds_to_us(rec.odom.t_s) == ticks[odom].stamp_us);
        CHECK(rec.odom.left_rad == doctest::Approx(ticks[odom].left_increment_rad).epsilon(1e-10));
        ++odom;
        break;
      case logio::RecordType::kTruth:
        CHECK(rec.truth.x_m == doctest::Approx(ticks[truth].truth_x_m).epsilon(1e-10));
        ++truth;
        break;
      case logio::RecordType::kScan:
        REQUIRE(scan < scans.size());
        CHECK(rec.scan.stamp_us == scans[scan].stamp_us);
        REQUIRE(rec.scan.count == scans[scan].count);
        for (int i = 0; i < rec.scan.count; ++i) {
          CHECK(rec.scan.obs[i].range_m == scans[scan].obs[i].range_m);
          CHECK(rec.scan.obs[i].bearing_rad == scans[scan].obs[i].bearing_rad);
        }
        ++scan;
        break;
      case logio::RecordType::kLandmark:
        ++landmarks;
        break;
      default:
        break;
    }
  }
  REQUIRE_MESSAGE(st == logio::ReadStatus::kEnd, err);
  CHECK(odom == ticks.size());
  CHECK(truth == ticks.size());
  CHECK(scan == scans.size());
  CHECK(landmarks == w.poles.size());
  CHECK(scans.size() == 300);
}
