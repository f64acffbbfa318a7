// `poleslam replay --format mrclam`, `mrclam-stats` and the TUM trajectory outputs, run as a
// user runs them, on the committed MRCLAM excerpt (tests/data/mrclam: the first 60 s of Dataset 1
// Robot 1, 10 s of Robot 3).
#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_run.hpp"
#include "logio/tum.hpp"
#include "test_support.hpp"

using poleslam::test::Outcome;
using poleslam::test::run_cli;

namespace {

const std::string& excerpt() {
  static const std::string dir = poleslam::test::data_path("mrclam");
  return dir;
}

/// The JSON of a run that completed: exit 0, or 3 when `unscored_ok` (no pose truth to score).
nlohmann::json json_of(const Outcome& o, bool unscored_ok = false) {
  REQUIRE_MESSAGE((o.exit_code == 0 || (unscored_ok && o.exit_code == 3)), o.output);
  return nlohmann::json::parse(poleslam::test::last_line(o.output));
}

std::vector<poleslam::logio::TumLine> read_tum_file(const std::string& path) {
  std::ifstream f(path);
  REQUIRE(f);
  std::vector<poleslam::logio::TumLine> out;
  std::string err;
  REQUIRE_MESSAGE(poleslam::logio::read_tum(&f, path, &out, &err), err);
  return out;
}

}  // namespace

TEST_CASE("replay --format mrclam: the adapter's counts are in the JSON") {
  const nlohmann::json j =
      json_of(run_cli("replay --format mrclam " + excerpt() + " --robot 1 --particles 50 --json"));
  const nlohmann::json& m = j["mrclam"];
  CHECK(m["scans"] == 103);
  CHECK(m["observations"] == 144);
  CHECK(m["robot_detections_dropped"] == 98);
  CHECK(m["clutter_detections"] == 0);
  CHECK(m["odometry_rows"] == 3296);
  CHECK(m["known_ids"] == false);
  CHECK(j["steps"] == 103);
  CHECK(j["landmarks_true"] == 15);
  CHECK(j["rejected_inputs"] == 0);
  CHECK(j["format"] == "mrclam");
}

TEST_CASE("a short replay of real data stays within its committed score") {
  // Measured on this excerpt (60 s, unknown association, 300 particles), seeds 1-10, before any
  // change of the filter for real data:
  //   fastslam1 at 8675dfa: pose RMSE 0.142-0.280 m (median 0.21); at f2a3e6e (site map):
  //     0.180-0.270 m (median 0.20); dead reckoning 0.202 m
  //   thesis (both): pose RMSE 0.147-0.213 m (median 0.165)
  //   fastslam2 at 57be011: pose RMSE 0.127-0.228 m (median 0.20)
  // and at 9ea1715 (range sd 0.038 m + 2.3 % of the range; 60 s are too short to show what it
  // does over the whole run, docs/mrclam.md): fastslam1 0.186-0.246 m (median 0.23; 0.161-0.232 m
  // at 47255da), thesis unchanged, fastslam2 0.176-0.284 m (median 0.22; 0.150-0.237 m at
  // 47255da). Still within the bounds, which are kept.
  // Bounds: the worst seed plus 40 %. A filter that loses track on real data goes far beyond.
  struct Case {
    const char* mode;
    double bound_m;
  };
  for (const Case c : {Case{"fastslam1", 0.40}, Case{"thesis", 0.30}, Case{"fastslam2", 0.32}}) {
    for (int seed = 1; seed <= 3; ++seed) {
      CAPTURE(c.mode);
      CAPTURE(seed);
      const nlohmann::json j = json_of(run_cli("replay --format mrclam " + excerpt() +
                                               " --robot 1 --particles 300 --mode " + c.mode +
                                               " --seed " + std::to_string(seed) + " --json"));
      CHECK(j["pose_rmse_m"].get<double>() <= c.bound_m);
      CHECK(j["landmarks_estimated"].get<int>() >= 3);
    }
  }
}

TEST_CASE("--trajectory and --truth-trajectory write TUM files on the data set's clock") {
  const std::string est = poleslam::test::temp_file("est.tum", "");
  const std::string truth = poleslam::test::temp_file("truth.tum", "");
  const nlohmann::json j =
      json_of(run_cli("replay --format mrclam " + excerpt() +
                      " --robot 1 --particles 50 --estimate-period 0.5 --trajectory " + est +
                      " --truth-trajectory " + truth + " --json"));
  const auto e = read_tum_file(est);
  const auto t = read_tum_file(truth);
  // One pose per scan, and between scans one at the first input 0.5 s after the last pose (the
  // inputs are at most 0.1 s apart, gaps filled): every stamp once, increasing, no hole.
  CHECK(e.size() > 103 + 50);
  for (size_t i = 1; i < e.size(); ++i) {
    CHECK(e[i].t_s > e[i - 1].t_s);
    CHECK(e[i].t_s - e[i - 1].t_s <= 0.6 + 1e-6);
  }
  // The truth starts with the pose at the first odometry row, 1248272272.841 s (the robot stood
  // at (3.57324, -3.33285) facing 2.3409 rad), then every truth row.
  REQUIRE(t.size() == 3308 - 347 + 1);
  CHECK(t[0].t_s == doctest::Approx(1248272272.841).epsilon(1e-15));
  CHECK(t[0].x == doctest::Approx(3.57324).epsilon(1e-5));
  CHECK(t[0].y == doctest::Approx(-3.33285).epsilon(1e-5));
  CHECK(poleslam::logio::tum_yaw_rad(t[0]) == doctest::Approx(2.3409).epsilon(1e-4));
  CHECK(t[0].z == 0.0);
  // The first estimate is the first scan's, 3.197 s later (1248272276.038 s).
  CHECK(e[0].t_s >= t[0].t_s);
  bool has_first_scan = false;
  for (const auto& p : e)
    has_first_scan = has_first_scan || std::fabs(p.t_s - 1248272276.038) < 1e-6;
  CHECK(has_first_scan);
  CHECK(j["scored_poses"].get<int64_t>() == static_cast<int64_t>(e.size()));
  std::remove(est.c_str());
  std::remove(truth.c_str());
}

TEST_CASE("sim --trajectory and a text-log replay write TUM files too") {
  const std::string est = poleslam::test::temp_file("sim_est.tum", "");
  const std::string truth = poleslam::test::temp_file("sim_truth.tum", "");
  Outcome o = run_cli("sim --particles 20 --trajectory " + est + " --truth-trajectory " + truth +
                      " --json");
  nlohmann::json j = json_of(o);
  CHECK(read_tum_file(est).size() == j["steps"].get<size_t>());
  CHECK(read_tum_file(truth).size() == j["ticks"].get<size_t>());
  o = run_cli("replay " + poleslam::test::data_path("golden/lab_short.log") +
              " --particles 20 --trajectory " + est + " --json");
  j = json_of(o);
  CHECK(read_tum_file(est).size() == j["steps"].get<size_t>());
  CHECK(run_cli("sim --particles 20 --trajectory /nonexistent_dir/t.tum").exit_code == 1);
  std::remove(est.c_str());
  std::remove(truth.c_str());
}

TEST_CASE("--write-log converts a robot to the text log, which replays to the same result") {
  const std::string log = poleslam::test::temp_file("robot1.log", "");
  const nlohmann::json direct =
      json_of(run_cli("replay --format mrclam " + excerpt() +
                      " --robot 1 --particles 200 --seed 4 --json --write-log " + log));
  const nlohmann::json via_log =
      json_of(run_cli("replay " + log + " --particles 200 --seed 4 --json"));
  for (const char* key : {"pose_rmse_m", "pose_rmse_aligned_m", "heading_rmse_rad", "map_rmse_m",
                          "landmarks_found", "landmarks_spurious", "steps", "scored_poses"}) {
    CAPTURE(key);
    CHECK(direct[key] == via_log[key]);
  }
  std::remove(log.c_str());
}

TEST_CASE("--dead-reckoning: the same inputs and scoring, no filter") {
  const nlohmann::json j = json_of(
      run_cli("replay --format mrclam " + excerpt() + " --robot 1 --dead-reckoning --json"));
  CHECK(j["mode"] == "dead-reckoning");
  CHECK(j["landmarks_estimated"] == 0);
  CHECK(j["steps"] == 103);
  CHECK(j["pose_rmse_m"].get<double>() > 0.05);  // commanded motion is not the truth
}

TEST_CASE("a robot without ground truth: start pose from its sightings, the map is scored") {
  const Outcome o =
      run_cli("replay --format mrclam " + excerpt() + " --robot 3 --particles 50 --json");
  // The run completes; no pose could be scored (exit 3), the map is.
  CHECK(o.exit_code == 3);
  const nlohmann::json j = json_of(o, true);
  CHECK(j["pose_scored"] == false);
  CHECK(j["map_scored"] == true);
  CHECK(o.output.find("no ground truth; start pose") != std::string::npos);
  CHECK(o.output.find("map RMSE") != std::string::npos);
  CHECK(j["mrclam"]["start_pose_fit"]["landmarks"].get<int>() >= 2);
  CHECK(j["mrclam"]["clutter_detections"] == 2);
  CHECK(j["map_registered"]["landmarks_found"].get<int>() >= 0);
  CHECK(o.output.find("map registered onto the truth") != std::string::npos);
  CHECK(j["landmarks_true"] == 15);
}

TEST_CASE("mrclam-stats on the excerpt, and its errors") {
  const nlohmann::json j = json_of(run_cli("mrclam-stats " + excerpt() + " --robot 1 --json"));
  CHECK(j["measurement"]["detections"] == 144);
  CHECK(j["measurement"]["range_m"]["sd"].get<double>() > 0.0);
  CHECK(j["motion"]["windows"].size() > 0);
  Outcome o = run_cli("mrclam-stats " + excerpt() + " --robot 3");
  CHECK(o.exit_code == 1);
  CHECK(o.output.find("no ground truth") != std::string::npos);
}

TEST_CASE("replay --format mrclam: bad folders and misplaced options are refused") {
  Outcome o = run_cli("replay --format mrclam /nonexistent/MRCLAM");
  CHECK(o.exit_code == 1);
  CHECK(o.output.find("/nonexistent/MRCLAM/Barcodes.dat") != std::string::npos);
  o = run_cli("replay --format mrclam " + excerpt() + " --robot 4");
  CHECK(o.exit_code == 1);
  CHECK(o.output.find("Robot4_Odometry.dat") != std::string::npos);
  o = run_cli("replay " + poleslam::test::data_path("golden/lab_short.log") + " --known-ids");
  CHECK(o.exit_code == 2);
  o = run_cli("replay --format mrclam " + excerpt() + " --robot 0");
  CHECK(o.exit_code != 0);
  CHECK_FALSE(o.signalled);
}
