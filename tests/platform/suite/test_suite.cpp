// The suite room: suite files, statistics over seeds, goals, one run through the product loop,
// thread-count independence, logs, and the shipped suite worlds.
#include <doctest/doctest.h>

#include <unistd.h>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include "logio/log.hpp"
#include "suite/evaluate.hpp"
#include "suite/run.hpp"
#include "suite/suite_file.hpp"

using namespace poleslam;
using namespace poleslam::suite;

namespace {

const std::string kSuiteDir = POLESLAM_SUITE_DIR;
const double kNaN = std::numeric_limits<double>::quiet_NaN();

sim::WorldConfig load(const std::string& file) {
  sim::WorldConfig w;
  std::string err;
  REQUIRE_MESSAGE(sim::load_world(kSuiteDir + "/" + file, &w, &err), err);
  return w;
}

double seg_distance(sim::Vec2 p, sim::Vec2 a, sim::Vec2 b) {
  const double ex = b.x_m - a.x_m, ey = b.y_m - a.y_m;
  const double len2 = ex * ex + ey * ey;
  double f = len2 > 0.0 ? ((p.x_m - a.x_m) * ex + (p.y_m - a.y_m) * ey) / len2 : 0.0;
  f = std::fmin(1.0, std::fmax(0.0, f));
  return std::hypot(p.x_m - a.x_m - f * ex, p.y_m - a.y_m - f * ey);
}

double path_distance(const sim::WorldConfig& w, sim::Vec2 p) {
  double d = 1e9;
  const size_t n = w.path.size();
  for (size_t i = 0; i + 1 < n + (w.closed ? 1 : 0); ++i) {
    d = std::fmin(d, seg_distance(p, w.path[i], w.path[(i + 1) % n]));
  }
  return d;
}

const Score& score(const RunResult& r, const std::string& name) {
  for (const Score& s : r.scores) {
    if (s.name == name) return s;
  }
  FAIL("no score " << name);
  return r.scores.front();
}

std::string temp_path(const std::string& name) {
  return "/tmp/poleslam_test_suite_" + std::to_string(::getpid()) + "_" + name;
}

}  // namespace

TEST_CASE("seed and scale lists: ranges, lists, errors") {
  std::vector<uint64_t> seeds;
  std::string err;
  REQUIRE(parse_seed_list("1-10", &seeds, &err));
  CHECK(seeds.size() == 10);
  CHECK(seeds.front() == 1);
  CHECK(seeds.back() == 10);
  REQUIRE(parse_seed_list("3, 1-2 ,7", &seeds, &err));
  CHECK(seeds == std::vector<uint64_t>{3, 1, 2, 7});
  REQUIRE(parse_seed_list("0", &seeds, &err));
  CHECK(seeds == std::vector<uint64_t>{0});
  for (const std::string bad :
       {"", "x", "5-3", "1-", "-2", "1,,2", "1,2,", "1-3,2", "1.5", "0-200000"}) {
    CAPTURE(bad);
    CHECK_FALSE(parse_seed_list(bad, &seeds, &err));
    CHECK(!err.empty());
  }
  std::vector<double> scales;
  REQUIRE(parse_scale_list("0.5,1,2", &scales, &err));
  CHECK(scales == std::vector<double>{0.5, 1.0, 2.0});
  for (const std::string bad : {"", "0", "-1", "1,1", "abc", "1e9", "nan"}) {
    CAPTURE(bad);
    CHECK_FALSE(parse_scale_list(bad, &scales, &err));
  }
}

TEST_CASE("suite file: fields, suite-wide goals before the world's own") {
  const std::string text =
      "name: t\n"
      "seeds: 2-4\n"
      "particles: 300\n"
      "mode: thesis\n"
      "noise_scales: [1, 2]\n"
      "goals:\n"
      "  - {score: landmarks_spurious, max: 2}\n"
      "worlds:\n"
      "  - world: offset_slip.yaml\n"
      "    simulator: features\n"
      "    goals:\n"
      "      - {score: pose_rmse_m, max: 0.05, scale: 1}\n"
      "      - {score: landmarks_found, min: 10, stat: median}\n"
      "      - {score: clutter, max: 0}\n"
      "  - {world: offset_slip.yaml, simulator: beam}\n";
  Suite s;
  std::string err;
  REQUIRE_MESSAGE(parse_suite(text, "t.yaml", kSuiteDir, &s, &err), err);
  CHECK(s.name == "t");
  CHECK(s.seeds == std::vector<uint64_t>{2, 3, 4});
  CHECK(s.particles == 300);
  CHECK(s.mode == estimator::Mode::kThesis);
  CHECK(s.noise_scales == std::vector<double>{1.0, 2.0});
  REQUIRE(s.worlds.size() == 2);
  CHECK(s.worlds[0].label == "offset_slip/features");
  CHECK(s.worlds[1].label == "offset_slip/beam");
  CHECK(s.worlds[0].world.poles.size() == 15);
  REQUIRE(s.worlds[0].goals.size() == 4);
  CHECK(s.worlds[0].goals[0].score == "landmarks_spurious");
  CHECK(s.worlds[0].goals[1].has_scale);
  CHECK(s.worlds[0].goals[1].describe() == "pose_rmse_m worst <= 0.05 at noise x1");
  CHECK(s.worlds[0].goals[2].bound == Goal::Bound::kMin);
  CHECK(s.worlds[0].goals[2].stat == Goal::Stat::kMedian);
  CHECK(s.worlds[0].goals[2].line == 13);
  REQUIRE(s.worlds[1].goals.size() == 1);
}

TEST_CASE("suite file: every mistake names the file, the line and what is wrong") {
  const std::string world = "worlds:\n  - {world: offset_slip.yaml, simulator: beam";
  struct Case {
    std::string text;
    std::string expect;
  } cases[] = {
      {"seeds: 1\nparticle: 10\n" + world + "}\n", "t.yaml:2: suite: unknown key 'particle'"},
      {"seeds: 1\n" + world + ", goal: []}\n", "t.yaml:3"},
      {"seeds: 1\n" + world + ", goals: [{score: pose_rmse, max: 1}]}\n", "unknown score"},
      {"seeds: 1\n" + world + ", goals: [{score: clutter, max: 1}]}\n", "unknown score"},
      {"seeds: 1\n" + world + ", goals: [{score: pose_rmse_m, max: 1, min: 0}]}\n", "exactly one"},
      {"seeds: 1\n" + world + ", goals: [{score: pose_rmse_m}]}\n", "exactly one"},
      {"seeds: 1\n" + world + ", goals: [{score: pose_rmse_m, max: 1, stat: mean}]}\n",
       "worst or median"},
      {"seeds: 1\nworlds:\n  - {world: offset_slip.yaml, simulator: rays}\n", "beam or features"},
      {"seeds: 1\nworlds:\n  - {world: no_such_world.yaml, simulator: beam}\n",
       "cannot open world file"},
      {"seeds: 1\n" + world + "}\n  - {world: offset_slip.yaml, simulator: beam}\n",
       "listed twice"},
      {"seeds: 3-1\n" + world + "}\n", "t.yaml:1: seeds"},
      {"seeds: [1, 1]\n" + world + "}\n", "duplicate seed"},
      {"seeds: 1\nparticles: 0\n" + world + "}\n", "particles"},
      {"seeds: 1\nmode: fastslam3\n" + world + "}\n", "t.yaml:2: mode"},
      {"seeds: 1\nnoise_scales: [1, 0]\n" + world + "}\n", "noise_scales[1]"},
      {"seeds: 1\n", "worlds"},
      {"seeds: 1\nworlds: [\n", "t.yaml:"},
  };
  for (const Case& c : cases) {
    CAPTURE(c.text);
    Suite s;
    std::string err;
    CHECK_FALSE(parse_suite(c.text, "t.yaml", kSuiteDir, &s, &err));
    CHECK_MESSAGE(err.find(c.expect) != std::string::npos, err);
  }
  Suite s;
  std::string err;
  CHECK_FALSE(load_suite("/nonexistent/suite.yaml", &s, &err));
  CHECK(err.find("/nonexistent/suite.yaml") != std::string::npos);
}

TEST_CASE("summary over seeds: median, worst in the score's bad direction, seed of the worst") {
  const std::vector<uint64_t> seeds{5, 6, 7, 8};
  ScoreSummary s = summarise("pose_rmse_m", true, {0.02, 0.05, 0.01, 0.05}, seeds);
  CHECK(s.median == doctest::Approx(0.035));
  CHECK(s.worst == 0.05);
  CHECK(s.worst_seed == 6);  // the first of equal worst values
  s = summarise("landmarks_found", false, {18, 12, 17}, {1, 2, 3});
  CHECK(s.median == 17);
  CHECK(s.worst == 12);
  CHECK(s.worst_seed == 2);
  // A value that could not be measured (no map at all) is the worst one.
  s = summarise("map_rmse_m", true, {0.1, kNaN, 0.2}, {1, 2, 3});
  CHECK(std::isnan(s.worst));
  CHECK(s.worst_seed == 2);
  CHECK(s.median == doctest::Approx(0.2));
  s = summarise("landmarks_found", false, {kNaN, 3}, {1, 2});
  CHECK(s.worst_seed == 1);
  CHECK(std::isnan(s.median));
}

TEST_CASE("goals: pass, fail, ratios to noise x1, not checked, failed groups") {
  Suite suite;
  suite.worlds.resize(1);
  suite.worlds[0].label = "w/features";
  auto goal = [](const std::string& score, Goal::Bound b, double v) {
    Goal g;
    g.score = score;
    g.bound = b;
    g.value = v;
    return g;
  };
  std::vector<Goal>& goals = suite.worlds[0].goals;
  goals.push_back(goal("pose_rmse_m", Goal::Bound::kMax, 0.05));
  goals.back().has_scale = true;
  goals.back().scale = 1.0;
  goals.push_back(goal("landmarks_found", Goal::Bound::kMin, 15));
  goals.push_back(goal("map_rmse_m", Goal::Bound::kMaxRatio, 2.0));
  goals.push_back(goal("pose_rmse_m", Goal::Bound::kMax, 0.05));
  goals.back().has_scale = true;
  goals.back().scale = 4.0;  // not run
  goals.push_back(goal("map_rmse_m", Goal::Bound::kMax, 1.0));
  goals.back().stat = Goal::Stat::kMedian;

  auto group = [](double scale, double pose, double found, double map) {
    GroupSummary g;
    g.noise_scale = scale;
    g.runs = 3;
    g.scores.push_back(ScoreSummary{"pose_rmse_m", true, pose / 2, pose, 3});
    g.scores.push_back(ScoreSummary{"landmarks_found", false, found + 1, found, 2});
    g.scores.push_back(ScoreSummary{"map_rmse_m", true, map / 2, map, 1});
    return g;
  };
  std::vector<GroupSummary> groups{group(1.0, 0.04, 15, 0.1), group(2.0, 0.2, 14, 0.25),
                                   group(0.5, 0.03, 16, kNaN)};
  const std::vector<GoalResult> r = check_goals(suite, groups);
  auto outcome = [&](size_t goal_index, double scale) {
    for (const GoalResult& g : r) {
      if (g.goal == &goals[goal_index] && g.noise_scale == scale) return g.outcome;
    }
    FAIL("no result for goal " << goal_index << " at x" << scale);
    return GoalResult::Outcome::kNotChecked;
  };
  using O = GoalResult::Outcome;
  CHECK(outcome(0, 1.0) == O::kPass);  // 0.04 <= 0.05, only at x1
  CHECK(r.size() == 1 + 3 + 2 + 1 + 3);
  CHECK(outcome(1, 1.0) == O::kPass);  // 15 >= 15
  CHECK(outcome(1, 2.0) == O::kFail);  // 14 < 15
  CHECK(outcome(1, 0.5) == O::kPass);
  CHECK(outcome(2, 2.0) == O::kFail);  // 0.25 > 2 x 0.1
  CHECK(outcome(2, 0.5) == O::kFail);  // NaN: no map, meets no bound
  CHECK(outcome(3, 4.0) == O::kNotChecked);
  CHECK(outcome(4, 2.0) == O::kPass);  // median 0.125
  for (const GoalResult& g : r) {
    if (g.goal == &goals[0]) {
      CHECK(g.seed == 3);
      CHECK(g.value == 0.04);
    }
    if (g.goal == &goals[2] && g.noise_scale == 2.0) CHECK(g.limit == doctest::Approx(0.2));
  }

  // Without the x1 group a ratio cannot be checked; a group with only failed runs fails.
  groups.erase(groups.begin());
  groups[0].errors = groups[0].runs;
  groups[0].scores.clear();
  const std::vector<GoalResult> r2 = check_goals(suite, groups);
  for (const GoalResult& g : r2) {
    if (g.goal == &goals[2] && g.noise_scale == 0.5) CHECK(g.outcome == O::kNotChecked);
    if (g.noise_scale == 2.0) CHECK(g.outcome == O::kFail);
  }
}

TEST_CASE("a run that scores no pose is an error, not a perfect score") {
  sim::WorldConfig w = load("offset_slip.yaml");
  w.laps = 1;
  w.lidar.scan_period_s = 1000.0;  // no scan in the whole drive: no estimate to score
  RunSpec spec;
  spec.kind = SimulatorKind::kFeatures;
  spec.world = &w;
  spec.particles = 16;
  spec.noise = SensorNoise{0.01, 0.003, 0};
  const RunResult r = run_world(spec);
  CHECK_FALSE(r.ok);
  CHECK(r.error.find("no pose was scored") != std::string::npos);
  CHECK(r.scores.empty());
}

TEST_CASE("true noise: the feature world's own; the beam world's measured on extraction") {
  const sim::WorldConfig w = load("hall_irregular.yaml");
  SensorNoise n;
  std::string err;
  REQUIRE(true_noise(SimulatorKind::kFeatures, w, &n, &err));
  CHECK(n.sigma_range_m == 0.015);
  CHECK(n.sigma_bearing_rad == 0.005);
  CHECK(n.samples == 0);
  REQUIRE_MESSAGE(true_noise(SimulatorKind::kBeam, w, &n, &err), err);
  MESSAGE("beam extraction on hall_irregular: range ", n.sigma_range_m, " m, bearing ",
          n.sigma_bearing_rad, " rad over ", n.samples, " poles");
  CHECK(n.samples > 1000);
  // The extraction's errors as SensorModel's comment measured them on the default world (1.0 cm,
  // 0.0019 rad r.m.s.: 1 cm beam noise and rounding, 0.5 degree beam spacing), within 40 %.
  CHECK(n.sigma_range_m > 0.006);
  CHECK(n.sigma_range_m < 0.015);
  CHECK(n.sigma_bearing_rad > 0.0011);
  CHECK(n.sigma_bearing_rad < 0.0027);
  // A world whose scanner never sees a pole cannot be measured.
  sim::WorldConfig blind = w;
  blind.lidar.max_range_m = 0.3;
  CHECK_FALSE(true_noise(SimulatorKind::kBeam, blind, &n, &err));
  CHECK(err.find("too few") != std::string::npos);
}

TEST_CASE("feature runs: a mounted scanner's observations reach the filter from the right place") {
  // GIVEN a nearly noise-free sensor mounted ahead, to the left and turned
  sim::WorldConfig w = load("offset_slip.yaml");
  w.laps = 1;
  w.robot.slip_sigma_rel = 0.002;
  w.robot.wheel_radius_error_rel = 0.0;
  w.robot.wheel_radius_diff_rel = 0.0;
  w.features.sigma_range_m = 0.002;
  w.features.sigma_bearing_rad = 0.0005;
  w.lidar.mount_x_m = 0.49;
  w.lidar.mount_y_m = 0.15;
  w.lidar.mount_yaw_rad = 0.3;
  RunSpec spec;
  spec.kind = SimulatorKind::kFeatures;
  spec.world = &w;
  spec.particles = 200;
  std::string err;
  REQUIRE(true_noise(spec.kind, w, &spec.noise, &err));
  const RunResult r = run_world(spec);
  REQUIRE_MESSAGE(r.ok, r.error);
  // THEN the map lands on the poles and the pose stays on the path
  MESSAGE("pose RMSE ", score(r, "pose_rmse_m").value, ", map RMSE ", score(r, "map_rmse_m").value);
  CHECK(score(r, "pose_rmse_m").value < 0.02);
  CHECK(score(r, "map_rmse_m").value < 0.03);
  CHECK(score(r, "landmarks_missed").value <= 1);
}

TEST_CASE("a run's log: settings, poles, one scan per filter step, readable by the log reader") {
  const sim::WorldConfig w = load("offset_slip.yaml");
  RunSpec spec;
  spec.kind = SimulatorKind::kFeatures;
  spec.world = &w;
  spec.particles = 16;
  std::string err;
  REQUIRE(true_noise(spec.kind, w, &spec.noise, &err));
  spec.log_path = temp_path("run.log");
  const RunResult r = run_world(spec);
  REQUIRE_MESSAGE(r.ok, r.error);
  logio::LogReader reader;
  REQUIRE_MESSAGE(reader.open(spec.log_path, &err), err);
  logio::Record rec;
  int64_t scans = 0, landmarks = 0, truths = 0, odoms = 0;
  std::set<std::string> params, metas;
  double mount_x = -1.0;
  logio::ReadStatus st;
  while ((st = reader.next(&rec, &err)) == logio::ReadStatus::kRecord) {
    switch (rec.type) {
      case logio::RecordType::kScan:
        ++scans;
        break;
      case logio::RecordType::kLandmark:
        ++landmarks;
        break;
      case logio::RecordType::kTruth:
        ++truths;
        break;
      case logio::RecordType::kOdom:
        ++odoms;
        break;
      case logio::RecordType::kParam:
        params.insert(rec.param.name);
        if (rec.param.name == "mount_x_m") mount_x = std::stod(rec.param.value);
        break;
      case logio::RecordType::kMeta:
        metas.insert(rec.meta.key);
        break;
      case logio::RecordType::kTwist:
      case logio::RecordType::kGyro:
        break;
    }
  }
  CHECK_MESSAGE(st == logio::ReadStatus::kEnd, err);
  CHECK(scans == static_cast<int64_t>(score(r, "steps").value));
  CHECK(landmarks == static_cast<int64_t>(w.poles.size()));
  CHECK(odoms == truths - 1);  // the first tick is the start pose
  CHECK(mount_x == 0.49);
  // Settings as param lines (replay applies them), the rest as meta lines.
  for (const char* p : {"wheel_radius_m", "track_width_m", "max_range_m", "fov_rad", "mount_x_m",
                        "mount_y_m", "mount_yaw_rad", "sigma_range_m", "sigma_bearing_rad"}) {
    CHECK_MESSAGE(params.count(p) == 1, p);
  }
  CHECK(params.size() == 9);
  CHECK(metas == std::set<std::string>{"world", "simulator", "seed"});
  std::remove(spec.log_path.c_str());
}

TEST_CASE("evaluate: the same results for any thread count; logs; reports") {
  Suite suite;
  std::string err;
  REQUIRE_MESSAGE(
      parse_suite(
          "name: tiny\nseeds: 1-2\nparticles: 48\nnoise_scales: [1, 2]\n"
          "goals: [{score: landmarks_spurious, max: 1000}, {score: pose_rmse_m, max: 1e-9}]\n"
          "worlds:\n  - {world: offset_slip.yaml, simulator: features}\n"
          "  - {world: offset_slip.yaml, simulator: beam}\n",
          "tiny.yaml", kSuiteDir, &suite, &err),
      err);
  for (SuiteWorld& w : suite.worlds) w.world.laps = 1;
  EvalOptions one;
  const EvalResult a = evaluate(suite, one);
  EvalOptions three;
  three.threads = 3;
  three.log_dir = temp_path("logs");
  size_t calls = 0;
  three.progress = [&](size_t done, size_t total) {
    ++calls;
    CHECK(done <= total);
  };
  const EvalResult b = evaluate(suite, three);
  CHECK(calls == 8);
  REQUIRE(a.runs.size() == 8);
  REQUIRE(b.runs.size() == a.runs.size());
  for (size_t i = 0; i < a.runs.size(); ++i) {
    REQUIRE_MESSAGE(a.runs[i].result.ok, a.runs[i].result.error);
    REQUIRE(b.runs[i].result.scores.size() == a.runs[i].result.scores.size());
    for (size_t k = 0; k < a.runs[i].result.scores.size(); ++k) {
      const double x = a.runs[i].result.scores[k].value, y = b.runs[i].result.scores[k].value;
      CHECK_MESSAGE((x == y || (std::isnan(x) && std::isnan(y))), a.runs[i].result.scores[k].name);
    }
  }
  // The noise scale reached the filter.
  CHECK(a.runs[1].result.sigma_range_m == 2.0f * a.runs[0].result.sigma_range_m);
  // One log per world and seed.
  size_t logs = 0;
  for (const auto& e : std::filesystem::directory_iterator(three.log_dir)) {
    (void)e;
    ++logs;
  }
  CHECK(logs == 4);
  CHECK(std::filesystem::exists(three.log_dir + "/offset_slip-beam-seed2.log"));
  std::filesystem::remove_all(three.log_dir);

  // Goals: an impossible bound fails, the whole evaluation fails, and the reports say so.
  CHECK_FALSE(a.passed());
  const std::string text = text_report(suite, a);
  CHECK(text.find("PASS        offset_slip/features") != std::string::npos);
  CHECK(text.find("FAIL        offset_slip/beam") != std::string::npos);
  CHECK(text.find("== offset_slip/beam") != std::string::npos);
  CHECK(text.find("pose_rmse_m") != std::string::npos);
  const nlohmann::json j = json_report(suite, a);
  CHECK(j["runs"].size() == 8);
  CHECK(j["summary"].size() == 4);
  CHECK(j["passed"] == false);
  CHECK(j["runs"][0]["scores"].contains("map_full_drops"));
  CHECK(j["runs"][0]["scores"].contains("clutter"));
  CHECK_FALSE(j["runs"][2 * 2]["scores"].contains("clutter"));  // a beam run
}

TEST_CASE("shipped suites: every world parses, is realistic and is what its name promises") {
  std::set<std::string> used;
  const std::set<std::string> suites{"full.yaml", "short.yaml", "gyro.yaml"};
  for (const std::string& file : suites) {
    Suite s;
    std::string err;
    REQUIRE_MESSAGE(load_suite(kSuiteDir + "/" + file, &s, &err), err);
    CHECK(!s.seeds.empty());
    for (const SuiteWorld& sw : s.worlds) {
      used.insert(std::filesystem::path(sw.file).filename().string());
      CHECK(!sw.goals.empty());
    }
  }
  // Every YAML file of the folder is a suite or a world one of them uses.
  for (const auto& e : std::filesystem::directory_iterator(kSuiteDir)) {
    const std::string name = e.path().filename().string();
    if (suites.count(name) == 1) continue;
    CHECK_MESSAGE(used.count(name) == 1, name << " is in no suite");
  }
  for (const std::string& file : used) {
    CAPTURE(file);
    const sim::WorldConfig w = load(file);
    for (size_t i = 0; i < w.poles.size(); ++i) {
      CHECK(path_distance(w, w.poles[i].centre) >= 1.0);  // not on the path
      for (size_t j = i + 1; j < w.poles.size(); ++j) {
        CHECK(std::hypot(w.poles[i].centre.x_m - w.poles[j].centre.x_m,
                         w.poles[i].centre.y_m - w.poles[j].centre.y_m) >= 1.0);
      }
    }
  }
  const sim::WorldConfig hall = load("hall_irregular.yaml");
  CHECK(hall.poles.size() >= 15);
  CHECK(hall.poles.size() <= 20);
  CHECK(hall.laps == 2);
  const sim::WorldConfig corridor = load("corridor_60m.yaml");
  double x_min = 1e9, x_max = -1e9;
  for (const sim::Vec2& p : corridor.path) {
    x_min = std::fmin(x_min, p.x_m);
    x_max = std::fmax(x_max, p.x_m);
  }
  CHECK(x_max - x_min >= 55.0);
  CHECK(corridor.poles.size() >= 16);
  const sim::WorldConfig site = load("site_43.yaml");
  CHECK(site.poles.size() >= 40);
  CHECK(static_cast<int32_t>(site.poles.size()) > estimator::kMaxLandmarks);
  // The gyro worlds are their originals plus a gyro, nothing else (docs/eval.md compares them).
  for (const auto& [copy, original] :
       {std::pair<const char*, const sim::WorldConfig*>{"hall_gyro.yaml", &hall},
        {"corridor_gyro.yaml", &corridor}}) {
    CAPTURE(copy);
    const sim::WorldConfig g = load(copy);
    CHECK(g.gyro.enabled);
    CHECK_FALSE(original->gyro.enabled);
    REQUIRE(g.poles.size() == original->poles.size());
    for (size_t i = 0; i < g.poles.size(); ++i) {
      CHECK(g.poles[i].centre.x_m == original->poles[i].centre.x_m);
      CHECK(g.poles[i].centre.y_m == original->poles[i].centre.y_m);
    }
    REQUIRE(g.path.size() == original->path.size());
    for (size_t i = 0; i < g.path.size(); ++i) CHECK(g.path[i].x_m == original->path[i].x_m);
    CHECK(g.walls.size() == original->walls.size());
    CHECK(g.laps == original->laps);
    CHECK(g.robot.slip_sigma_rel == original->robot.slip_sigma_rel);
    CHECK(g.lidar.mount_x_m == original->lidar.mount_x_m);
    CHECK(g.features.miss_prob == original->features.miss_prob);
  }
  const sim::WorldConfig offset = load("offset_slip.yaml");
  CHECK(offset.lidar.mount_x_m == 0.49);
  CHECK(offset.robot.slip_sigma_rel == 0.015);
  const sim::WorldConfig mc = load("misses_clutter.yaml");
  CHECK(mc.features.miss_prob == 0.08);
  CHECK(mc.features.clutter_per_scan == 0.05);
  const sim::WorldConfig wh = load("warehouse_busy.yaml");
  CHECK(wh.walkers.size() >= 3);
}
