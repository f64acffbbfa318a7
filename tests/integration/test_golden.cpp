// Golden trace ("change indication"): a short simulated log is replayed through the product
// pipeline in both modes and every estimate is compared, digit for digit, with the committed
// trace. Any change of output fails this test. To accept a change on purpose:
//   POLESLAM_REGENERATE_GOLDEN=1 build/tests/test_golden   (then review and commit
//   tests/data/golden)
#include <doctest/doctest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "estimator/particle_filter_cpu.hpp"
#include "logio/log.hpp"
#include "pipeline/slam_runner.hpp"
#include "test_support.hpp"

using namespace poleslam;

namespace {

std::string replay_trace(estimator::Mode mode) {
  logio::LogReader reader;
  std::string err;
  REQUIRE_MESSAGE(reader.open(test::data_path("golden/lab_short.log"), &err), err);
  estimator::FilterConfig cfg;
  cfg.mode = mode;
  cfg.particles = 256;
  cfg.seed = 7;
  std::vector<logio::Record> records;
  logio::Record r;
  bool have_start = false;
  while (reader.next(&r, &err) == logio::ReadStatus::kRecord) {
    if (r.type == logio::RecordType::kTruth && !have_start) {
      cfg.initial_pose =
          estimator::Pose2{static_cast<float>(r.truth.x_m), static_cast<float>(r.truth.y_m),
                           static_cast<float>(r.truth.theta_rad)};
      have_start = true;
    }
    records.push_back(r);
  }
  REQUIRE(err.empty());
  estimator::ParticleFilterCpu filter;
  REQUIRE(filter.init(cfg) == estimator::Status::kOk);
  pipeline::SlamRunner runner(&filter);
  std::ostringstream out;
  out << "# stamp_us,x_m,y_m,theta_rad,neff,landmarks,resampled\n";
  char line[256];
  for (const logio::Record& rec : records) {
    if (rec.type == logio::RecordType::kOdom) {
      runner.on_odom(logio::seconds_to_us(rec.odom.t_s), rec.odom.left_rad, rec.odom.right_rad);
    } else if (rec.type == logio::RecordType::kScan) {
      runner.on_scan(rec.scan);
      const estimator::Estimate& e = filter.estimate();
      std::snprintf(line, sizeof line, "%llu,%.9g,%.9g,%.9g,%.9g,%d,%d\n",
                    static_cast<unsigned long long>(e.stamp_us), e.pose.x_m, e.pose.y_m,
                    e.pose.theta_rad, e.neff, e.landmark_count, e.resampled ? 1 : 0);
      out << line;
    }
  }
  return out.str();
}

void check_golden(estimator::Mode mode, const std::string& name) {
  const std::string trace = replay_trace(mode);
  const std::string path = test::data_path("golden/" + name);
  if (std::getenv("POLESLAM_REGENERATE_GOLDEN") != nullptr) {
    std::ofstream(path) << trace;
    MESSAGE("regenerated " << path);
    return;
  }
  std::ifstream f(path);
  REQUIRE_MESSAGE(f.good(), "missing golden file " << path);
  std::stringstream expected;
  expected << f.rdbuf();
  // Compare line by line so a failure names the first differing estimate.
  std::istringstream a(trace), b(expected.str());
  std::string la, lb;
  int line_no = 0;
  while (true) {
    const bool more_a = static_cast<bool>(std::getline(a, la));
    const bool more_b = static_cast<bool>(std::getline(b, lb));
    ++line_no;
    if (!more_a && !more_b) break;
    INFO(name << " line " << line_no);
    REQUIRE(more_a == more_b);
    REQUIRE(la == lb);
  }
  CHECK(line_no > 100);
}

}  // namespace

TEST_CASE("golden trace: fastslam1") {
  check_golden(estimator::Mode::kFastSlam1, "lab_short_fastslam1.csv");
}
TEST_CASE("golden trace: thesis") {
  check_golden(estimator::Mode::kThesis, "lab_short_thesis.csv");
}
