// The MRCLAM adapter: counts on the committed excerpt of Dataset 1 (tests/data/mrclam, counted
// independently with awk: tests/data/mrclam/README.md), and each real-data situation on small
// constructed files.
#include <doctest/doctest.h>

#include <cmath>
#include <string>
#include <vector>

#include "mrclam/dataset.hpp"
#include "mrclam/start_pose.hpp"
#include "mrclam_synth.hpp"
#include "test_support.hpp"

using namespace poleslam;
using poleslam::test::TempDataset;

namespace {

using poleslam::units::kPi;

struct Stream {
  std::vector<logio::Record> records;
  std::string error;
  bool ok = false;
};

Stream read_all(const mrclam::DatasetOptions& o, mrclam::DatasetStats* stats = nullptr) {
  Stream s;
  mrclam::DatasetReader r;
  if (!r.open(o, &s.error)) return s;
  logio::Record rec;
  for (;;) {
    const logio::ReadStatus st = r.next(&rec, &s.error);
    if (st == logio::ReadStatus::kError) return s;
    if (st == logio::ReadStatus::kEnd) break;
    s.records.push_back(rec);
  }
  if (stats != nullptr) *stats = r.stats();
  s.ok = true;
  return s;
}

std::vector<const logio::Record*> of_type(const Stream& s, logio::RecordType t) {
  std::vector<const logio::Record*> out;
  for (const logio::Record& r : s.records) {
    if (r.type == t) out.push_back(&r);
  }
  return out;
}

double time_of(const logio::Record& r) {
  switch (r.type) {
    case logio::RecordType::kTwist:
      return r.twist.t_s;
    case logio::RecordType::kScan:
      return r.scan_t_s;
    case logio::RecordType::kTruth:
      return r.truth.t_s;
    default:
      return -1.0;
  }
}

mrclam::DatasetOptions excerpt(int robot) {
  mrclam::DatasetOptions o;
  o.dir = test::data_path("mrclam");
  o.robot = robot;
  return o;
}

mrclam::DatasetOptions in(const TempDataset& d) {
  mrclam::DatasetOptions o;
  o.dir = d.dir();
  o.emit_settings = false;
  return o;
}

}  // namespace

TEST_CASE("parse_time_us parses decimal seconds exactly") {
  uint64_t t = 0;
  REQUIRE(mrclam::parse_time_us("1248272272.841", &t));
  CHECK(t == 1248272272841000ULL);
  REQUIRE(mrclam::parse_time_us("7", &t));
  CHECK(t == 7000000ULL);
  REQUIRE(mrclam::parse_time_us("0.0000015", &t));
  CHECK(t == 2ULL);  // seventh decimal rounds half up
  REQUIRE(mrclam::parse_time_us(".5", &t));
  CHECK(t == 500000ULL);
  CHECK_FALSE(mrclam::parse_time_us("", &t));
  CHECK_FALSE(mrclam::parse_time_us("-1.0", &t));
  CHECK_FALSE(mrclam::parse_time_us("1.2.3", &t));
  CHECK_FALSE(mrclam::parse_time_us("1e9", &t));
  CHECK_FALSE(mrclam::parse_time_us("99999999999999999999", &t));
}

TEST_CASE("Dataset 1 Robot 1 excerpt: rows, scans, observations and drops add up") {
  mrclam::DatasetStats st;
  const Stream s = read_all(excerpt(1), &st);
  REQUIRE_MESSAGE(s.ok, s.error);
  // Odometry: 3296 rows, no duplicate stamp, 6 gaps over 0.1 s filled with 35 re-issued inputs.
  CHECK(st.odometry_rows == 3296);
  CHECK(st.odometry_duplicate_stamps == 0);
  CHECK(st.odometry_gaps_filled == 6);
  CHECK(st.odometry_fill_records == 35);
  CHECK(st.twist_records == 3296 + 35);
  CHECK(of_type(s, logio::RecordType::kTwist).size() == 3296 + 35);
  // Measurements: 242 rows, 98 of robots (dropped), 144 of landmarks in 103 frames; 42 frames
  // saw only robots. No barcode outside the tables in this excerpt.
  CHECK(st.measurement_rows == 242);
  CHECK(st.robot_detections_dropped == 98);
  CHECK(st.landmark_detections == 144);
  CHECK(st.clutter_detections == 0);
  CHECK(st.scans == 103);
  CHECK(st.observations == 144);
  CHECK(st.frames_without_landmarks == 42);
  CHECK(st.measurements_before_start == 0);
  CHECK(of_type(s, logio::RecordType::kScan).size() == 103);
  int64_t robots = 0;
  for (const auto& kv : st.robot_dropped_by_subject) {
    CHECK((kv.first >= 1 && kv.first <= 5));
    robots += kv.second;
  }
  CHECK(robots == 98);
  // Truth: 3308 rows, 347 of them while the robot stood before its odometry starts; the pose at
  // t = 0 is interpolated and emitted first.
  CHECK(st.truth_rows == 3308);
  CHECK(st.truth_before_start == 347);
  CHECK(st.truth_records == 3308 - 347 + 1);
  // Landmark truth: the 15 landmarks (subjects 6-20), and the shipped settings first.
  CHECK(of_type(s, logio::RecordType::kLandmark).size() == 15);
  CHECK(s.records.front().type == logio::RecordType::kParam);
}

TEST_CASE("the excerpt's records are in time order; at equal times motion, scan, truth") {
  const Stream s = read_all(excerpt(1));
  REQUIRE_MESSAGE(s.ok, s.error);
  double last = -1.0;
  int last_rank = -1;
  for (const logio::Record& r : s.records) {
    const double t = time_of(r);
    if (t < 0.0) continue;
    const int rank =
        r.type == logio::RecordType::kTwist ? 0 : (r.type == logio::RecordType::kScan ? 1 : 2);
    CHECK(t >= last);
    if (t == last) CHECK(rank > last_rank);
    last = t;
    last_rank = rank;
  }
  // t = 0 is the first odometry row (1248272272.841 s): a twist and the interpolated truth.
  const auto twists = of_type(s, logio::RecordType::kTwist);
  const auto truths = of_type(s, logio::RecordType::kTruth);
  CHECK(twists.front()->twist.t_s == 0.0);
  CHECK(twists.front()->twist.v_mps == 0.074);
  CHECK(truths.front()->truth.t_s == 0.0);
  // Between the rows at 272.838 s (x 3.5732341) and 272.868 s (x 3.5733015): 3 of 30 ms.
  CHECK(truths.front()->truth.x_m ==
        doctest::Approx(3.5732341 + 0.1 * (3.5733015 - 3.5732341)).epsilon(1e-12));
  CHECK(truths[1]->truth.t_s == doctest::Approx(0.027));
}

TEST_CASE("identities: unknown by default, subject numbers with known_ids") {
  for (const bool known : {false, true}) {
    CAPTURE(known);
    mrclam::DatasetOptions o = excerpt(1);
    o.known_ids = known;
    const Stream s = read_all(o);
    REQUIRE_MESSAGE(s.ok, s.error);
    for (const logio::Record* r : of_type(s, logio::RecordType::kScan)) {
      for (int32_t k = 0; k < r->scan.count; ++k) {
        const int32_t id = r->scan.obs[k].known_id;
        if (known) {
          CHECK((id >= 6 && id <= 20));
        } else {
          CHECK(id == -1);
        }
      }
    }
  }
}

TEST_CASE("Robot 3 excerpt: a barcode in no table is kept as clutter without identity") {
  mrclam::DatasetOptions o = excerpt(3);
  o.known_ids = true;
  mrclam::DatasetStats st;
  const Stream s = read_all(o, &st);
  REQUIRE_MESSAGE(s.ok, s.error);
  // 51 rows: barcode 43 twice (in no table), the rest landmarks; 44 frames. No truth file.
  CHECK(st.measurement_rows == 51);
  CHECK(st.clutter_detections == 2);
  REQUIRE(st.clutter_by_barcode.count(43) == 1);
  CHECK(st.clutter_by_barcode.at(43) == 2);
  CHECK(st.landmark_detections == 49);
  CHECK(st.observations == 51);
  CHECK(st.scans == 44);
  CHECK(st.odometry_rows == 704);
  CHECK(st.truth_rows == 0);
  CHECK(of_type(s, logio::RecordType::kTruth).empty());
  int unknown = 0;
  for (const logio::Record* r : of_type(s, logio::RecordType::kScan)) {
    for (int32_t k = 0; k < r->scan.count; ++k) unknown += r->scan.obs[k].known_id < 0;
  }
  CHECK(unknown == 2);
}

TEST_CASE("clocks that do not start together") {
  TempDataset d("clocks");
  SUBCASE("truth before odometry: the start pose is interpolated, across the heading wrap") {
    d.write("Robot1_Odometry.dat", "10.000 0.1 0.0\n10.010 0.1 0.0\n10.020 0.1 0.0\n");
    // Heading 3.1 at 9.9 s and -3.1 at 10.1 s: 0.083 rad apart across +-pi, so at 10.0 s pi.
    d.write("Robot1_Groundtruth.dat", "9.900 1.0 2.0 3.1\n10.100 3.0 2.0 -3.1\n");
    d.write("Robot1_Measurement.dat", "9.500 72 2.0 0.1\n10.015 72 2.0 0.1\n");
    mrclam::DatasetStats st;
    const Stream s = read_all(in(d), &st);
    REQUIRE_MESSAGE(s.ok, s.error);
    const auto truths = of_type(s, logio::RecordType::kTruth);
    REQUIRE(truths.size() == 2);
    CHECK(truths[0]->truth.t_s == 0.0);
    CHECK(truths[0]->truth.x_m == doctest::Approx(2.0));
    CHECK(std::fabs(std::fabs(truths[0]->truth.theta_rad) - kPi) < 1e-9);
    CHECK(truths[1]->truth.t_s == doctest::Approx(0.1));
    CHECK(st.truth_before_start == 1);
    CHECK(st.measurements_before_start == 1);
    const auto scans = of_type(s, logio::RecordType::kScan);
    REQUIRE(scans.size() == 1);
    CHECK(scans[0]->scan.stamp_us == 15000);
  }
  SUBCASE("truth after odometry: the start is the first truth; the command in force at t = 0") {
    d.write("Robot1_Odometry.dat", "9.000 0.05 0.0\n9.500 0.07 0.2\n10.050 0.09 0.0\n");
    d.write("Robot1_Groundtruth.dat", "10.000 1.0 2.0 0.5\n10.100 1.0 2.0 0.5\n");
    d.write("Robot1_Measurement.dat", "9.800 72 2.0 0.1\n");
    mrclam::DatasetOptions o = in(d);
    o.max_hold_s = 1.0;
    mrclam::DatasetStats st;
    const Stream s = read_all(o, &st);
    REQUIRE_MESSAGE(s.ok, s.error);
    const auto twists = of_type(s, logio::RecordType::kTwist);
    REQUIRE(twists.size() == 2);
    CHECK(twists[0]->twist.t_s == 0.0);
    CHECK(twists[0]->twist.v_mps == 0.07);  // the 9.5 s command, still in force at 10 s
    CHECK(twists[1]->twist.t_s == doctest::Approx(0.05));
    CHECK(st.odometry_before_start == 1);  // the 9.0 s row, superseded before the start
    CHECK(st.measurements_before_start == 1);
    CHECK(of_type(s, logio::RecordType::kTruth).front()->truth.t_s == 0.0);
  }
}

TEST_CASE("odometry: repeated stamps, rows out of order, and gaps") {
  TempDataset d("odom");
  d.write("Robot1_Measurement.dat", "# nothing seen\n");
  d.write("Robot1_Odometry.dat",
          "# Time v omega\n"
          "1.000 0.1 0.0\n"
          "1.010 0.2 0.0\n"
          "1.010 0.3 0.1\n"  // same stamp: this command supersedes the previous row
          "1.005 9.9 9.9\n"  // older than its predecessor: dropped
          "1.020 0.3 0.1\n"
          "2.020 0.0 0.0\n");  // a 1 s stall of the logger
  mrclam::DatasetStats st;
  const Stream s = read_all(in(d), &st);
  REQUIRE_MESSAGE(s.ok, s.error);
  CHECK(st.odometry_rows == 6);
  CHECK(st.odometry_duplicate_stamps == 1);
  CHECK(st.odometry_out_of_order == 1);
  // The 1 s gap is cut into 50 even pieces of 20 ms by 49 re-issued copies of the held command.
  CHECK(st.odometry_gaps_filled == 1);
  CHECK(st.odometry_fill_records == 49);
  CHECK(st.odometry_longest_gap_s == doctest::Approx(1.0));
  const auto tw = of_type(s, logio::RecordType::kTwist);
  REQUIRE(tw.size() == 4 + 49);
  CHECK(tw[1]->twist.v_mps == 0.3);
  CHECK(tw[1]->twist.t_s == doctest::Approx(0.010));
  for (size_t i = 3; i < 3 + 49; ++i) {
    CHECK(tw[i]->twist.v_mps == 0.3);
    CHECK(tw[i]->twist.omega_radps == 0.1);
    CHECK(tw[i]->twist.t_s - tw[i - 1]->twist.t_s == doctest::Approx(0.020).epsilon(1e-9));
  }
  CHECK(tw.back()->twist.t_s == doctest::Approx(1.020));
  CHECK(tw.back()->twist.v_mps == 0.0);
}

TEST_CASE("one corrupt stamp far ahead is dropped, not a 30 s gap that loses the rest") {
  TempDataset d("spike");
  d.write("Robot1_Measurement.dat", "1.015 72 2.0 0.1\n31.015 72 2.0 0.1\n1.035 72 2.0 0.1\n");
  d.write("Robot1_Groundtruth.dat", "1.000 0 0 0\n1.020 0 0 0\n31.020 0 0 0\n1.040 0 0 0\n");
  d.write("Robot1_Odometry.dat",
          "1.000 0.1 0.0\n1.010 0.1 0.0\n31.020 0.1 0.0\n1.030 0.1 0.0\n1.040 0.1 0.0\n");
  mrclam::DatasetStats st;
  const Stream s = read_all(in(d), &st);
  REQUIRE_MESSAGE(s.ok, s.error);
  CHECK(st.odometry_out_of_order == 1);
  CHECK(st.measurements_out_of_order == 1);
  CHECK(st.truth_out_of_order == 1);
  CHECK(st.odometry_fill_records == 0);
  CHECK(of_type(s, logio::RecordType::kTwist).size() == 4);
  CHECK(of_type(s, logio::RecordType::kScan).size() == 2);
  CHECK(of_type(s, logio::RecordType::kTruth).size() == 3);
  CHECK(time_of(s.records.back()) == doctest::Approx(0.040));
}

TEST_CASE("an odometry outage longer than max_fill_gap_s is not filled") {
  TempDataset d("outage");
  d.write("Robot1_Measurement.dat", "");
  d.write("Robot1_Odometry.dat", "1.000 0.1 0.0\n21.000 0.1 0.0\n21.010 0.1 0.0\n");
  mrclam::DatasetStats st;
  const Stream s = read_all(in(d), &st);
  REQUIRE_MESSAGE(s.ok, s.error);
  CHECK(st.odometry_long_gaps == 1);
  CHECK(st.odometry_gaps_filled == 0);
  CHECK(st.odometry_fill_records == 0);
  CHECK(st.odometry_longest_gap_s == doctest::Approx(20.0));
  CHECK(of_type(s, logio::RecordType::kTwist).size() == 3);
}

TEST_CASE("measurements: frames, robots, clutter, bursts and invalid rows") {
  TempDataset d("meas");
  d.write("Robot1_Odometry.dat", "0.000 0.1 0.0\n0.010 0.1 0.0\n");
  std::string m;
  m += "0.100 72 2.0 0.1\n0.100 5 3.0 0.0\n0.100 99 4.0 -0.2\n";  // landmark, robot, clutter
  m += "0.200 5 3.0 0.0\n";                                       // a frame of a robot only
  m += "0.300 27 -1.0 0.1\n0.300 27 2.0 7.0\n";                   // invalid range, bearing
  for (int k = 0; k < 40; ++k) m += "0.400 54 " + std::to_string(1.0 + 0.1 * k) + " 0.0\n";
  m += "0.350 70 2.0 0.0\n";   // older than the 0.4 s frame: dropped
  m += "40.000 70 2.0 0.0\n";  // after a long time without detections
  d.write("Robot1_Measurement.dat", m);
  mrclam::DatasetOptions o = in(d);
  o.known_ids = true;
  mrclam::DatasetStats st;
  const Stream s = read_all(o, &st);
  REQUIRE_MESSAGE(s.ok, s.error);
  const auto scans = of_type(s, logio::RecordType::kScan);
  REQUIRE(scans.size() == 3);
  // One frame, one scan: the landmark (id 6) and the clutter (id -1); the robot is dropped.
  REQUIRE(scans[0]->scan.count == 2);
  CHECK(scans[0]->scan.obs[0].known_id == 6);
  CHECK(scans[0]->scan.obs[1].known_id == -1);
  CHECK(scans[0]->scan.stamp_us == 100000);
  CHECK(st.robot_detections_dropped == 2);
  CHECK(st.robot_dropped_by_subject.at(1) == 2);
  CHECK(st.clutter_by_barcode.at(99) == 1);
  CHECK(st.frames_without_landmarks == 2);  // the robot-only frame and the invalid one
  CHECK(st.measurements_invalid == 2);
  // A burst beyond the scan's capacity keeps the first kMaxObservations and counts the rest.
  CHECK(scans[1]->scan.count == static_cast<int32_t>(estimator::kMaxObservations));
  CHECK(scans[1]->scan_dropped == 40 - static_cast<int32_t>(estimator::kMaxObservations));
  CHECK(st.scan_overflow_dropped == 40 - static_cast<int32_t>(estimator::kMaxObservations));
  CHECK(st.measurements_out_of_order == 1);
  CHECK(st.longest_scan_gap_s == doctest::Approx(39.6));
  CHECK(st.measurement_rows == 3 + 1 + 2 + 40 + 1 + 1);
}

TEST_CASE("malformed files stop the reader with the file and line") {
  TempDataset d("bad");
  d.write("Robot1_Measurement.dat", "");
  SUBCASE("a missing column") {
    d.write("Robot1_Odometry.dat", "1.000 0.1 0.0\n1.010 0.1\n");
    const Stream s = read_all(in(d));
    CHECK_FALSE(s.ok);
    CHECK(s.error.find("Robot1_Odometry.dat:2") != std::string::npos);
  }
  SUBCASE("a number that is not one") {
    d.write("Robot1_Odometry.dat", "1.000 0.1 0.0\n1.010 0.1 nan\n");
    const Stream s = read_all(in(d));
    CHECK_FALSE(s.ok);
    CHECK(s.error.find("Robot1_Odometry.dat:2") != std::string::npos);
  }
  SUBCASE("a negative time") {
    d.write("Robot1_Odometry.dat", "-1.000 0.1 0.0\n");
    const Stream s = read_all(in(d));
    CHECK_FALSE(s.ok);
    CHECK(s.error.find("Robot1_Odometry.dat:1") != std::string::npos);
  }
  SUBCASE("a barcode that is not an integer") {
    d.write("Robot1_Odometry.dat", "1.000 0.1 0.0\n");
    d.write("Robot1_Measurement.dat", "1.000 7.5 2.0 0.0\n");
    const Stream s = read_all(in(d));
    CHECK_FALSE(s.ok);
    CHECK(s.error.find("Robot1_Measurement.dat:1") != std::string::npos);
  }
  SUBCASE("a robot without files") {
    mrclam::DatasetOptions o = in(d);
    o.robot = 4;
    const Stream s = read_all(o);
    CHECK_FALSE(s.ok);
    CHECK(s.error.find("Robot4_Odometry.dat") != std::string::npos);
  }
}

TEST_CASE("the shipped settings parse and name only filter settings with values") {
  std::vector<logio::ParamRecord> p;
  std::string err;
  REQUIRE_MESSAGE(mrclam::dataset_settings(&p, &err), err);
  bool have_range = false;
  for (const logio::ParamRecord& r : p) {
    CHECK_FALSE(r.value.empty());
    have_range = have_range || r.name == "sigma_range_m";
  }
  CHECK(have_range);
  CHECK_FALSE(mrclam::parse_settings_yaml("other: 1\n", "x.yaml", &p, &err));
  CHECK(err.find("x.yaml") != std::string::npos);
  CHECK_FALSE(mrclam::parse_settings_yaml("filter: [1, 2\n", "y.yaml", &p, &err));
  CHECK(err.find("y.yaml") != std::string::npos);
}

TEST_CASE("a robot without truth: the start pose from its first sightings") {
  // GIVEN a robot starting at a known pose, with exact detections and commanded motion
  TempDataset d("start");
  test::SynthOptions so;
  so.seconds = 30.0;
  so.range_noise_m = 0.0;
  so.bearing_noise_rad = 0.0;
  so.write_truth = false;
  test::write_synthetic_robot(d, so);
  mrclam::StartPoseFit fit;
  std::string err;
  REQUIRE_MESSAGE(mrclam::fit_start_pose(in(d), 20.0, &fit, &err), err);
  // THEN the fit is the start pose (float dead reckoning over 20 s is the only error)
  CHECK(fit.pose.x_m == doctest::Approx(test::kSynthStart.x).epsilon(1e-3));
  CHECK(fit.pose.y_m == doctest::Approx(test::kSynthStart.y).epsilon(1e-3));
  CHECK(fit.pose.theta_rad == doctest::Approx(test::kSynthStart.th).epsilon(1e-3));
  CHECK(fit.landmarks >= 2);
  CHECK(fit.rms_residual_m < 1e-3);
  // AND a window with a single landmark in it is refused
  d.write("Robot1_Measurement.dat", "1000000000.500 72 2.0 0.1\n1000000001.500 72 2.0 0.1\n");
  CHECK_FALSE(mrclam::fit_start_pose(in(d), 20.0, &fit, &err));
  CHECK(err.find("fewer than two landmarks") != std::string::npos);
}
