// The command-line contract: bad input gives a clear message and a non-zero exit, never a
// crash; --json puts one JSON object on the last line.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_run.hpp"
#include "estimator/capacity.hpp"
#include "estimator/config_table.hpp"
#include "setting_samples.hpp"
#include "test_support.hpp"

namespace {

using poleslam::test::Outcome;
using poleslam::test::temp_file;

Outcome run(const std::string& args) {
  return poleslam::test::run_cli(args);
}

}  // namespace

TEST_CASE("unknown command and unknown flag") {
  Outcome o = run("frobnicate");
  CHECK(o.exit_code == 2);
  CHECK(o.output.find("unknown command") != std::string::npos);
  o = run("sim --no-such-flag");
  CHECK(o.exit_code != 0);
  CHECK_FALSE(o.signalled);
  CHECK(o.output.find("no-such-flag") != std::string::npos);
}

TEST_CASE("negative or absurd particle counts are refused") {
  Outcome o = run("sim --particles -5");
  CHECK(o.exit_code != 0);
  CHECK_FALSE(o.signalled);
  o = run("bench --particles 0");
  CHECK(o.exit_code != 0);
  o = run("replay /dev/null --particles abc");
  CHECK(o.exit_code != 0);
}

TEST_CASE("replay: unreadable file is named") {
  const Outcome o = run("replay /nonexistent/run.log");
  CHECK(o.exit_code != 0);
  CHECK(o.output.find("/nonexistent/run.log") != std::string::npos);
}

TEST_CASE("replay: a malformed line is reported with file and line") {
  const std::string path =
      temp_file("bad.log", "# comment\nodom,0.1,0.5,0.5\ntruth,0.1,0,0,0\nodom,0.2,oops,0.5\n");
  const Outcome o = run("replay " + path);
  CHECK(o.exit_code != 0);
  CHECK_FALSE(o.signalled);
  CHECK(o.output.find(path + ":4") != std::string::npos);
  std::remove(path.c_str());
}

TEST_CASE("replay: NaN and unknown records are refused") {
  const std::string nan_log = temp_file("nan.log", "odom,0.1,nan,0.5\n");
  Outcome o = run("replay " + nan_log);
  CHECK(o.exit_code != 0);
  CHECK(o.output.find(nan_log + ":1") != std::string::npos);
  const std::string unk = temp_file("unk.log", "odom,0.1,0.1,0.1\nwarp,0.2,1\n");
  o = run("replay " + unk);
  CHECK(o.exit_code != 0);
  CHECK(o.output.find(unk + ":2") != std::string::npos);
  std::remove(nan_log.c_str());
  std::remove(unk.c_str());
}

TEST_CASE("replay --json ends with one JSON object carrying the contract keys") {
  const Outcome o = run("replay " + poleslam::test::data_path("golden/lab_short.log") +
                        " --particles 100 --json");
  REQUIRE(o.exit_code == 0);
  const size_t last = o.output.rfind("\n{");
  REQUIRE(last != std::string::npos);
  const std::string j = o.output.substr(last + 1);
  CHECK(j.find('\n') == j.size() - 1);  // one line
  for (const char* key :
       {"pose_rmse_m", "pose_rmse_aligned_m", "heading_rmse_rad", "map_rmse_m", "landmarks_found",
        "landmarks_true", "landmarks_spurious", "steps", "mean_step_us"}) {
    CHECK_MESSAGE(j.find(std::string("\"") + key + "\"") != std::string::npos, key);
  }
}

TEST_CASE("bench --json reports the contract keys") {
  const Outcome o = run("bench --particles 64 --steps 20 --json");
  REQUIRE(o.exit_code == 0);
  for (const char* key :
       {"particles", "mode", "backend", "threads", "median_step_us", "p99_step_us"}) {
    CHECK_MESSAGE(o.output.find(std::string("\"") + key + "\"") != std::string::npos, key);
  }
}

TEST_CASE("bad --param values are refused") {
  Outcome o = run("bench --particles 0");
  CHECK(o.exit_code != 0);
  o = run("sim --param sigma_range_m=nan");
  CHECK(o.exit_code != 0);
  CHECK(o.output.find("sigma_range_m") != std::string::npos);
  o = run("sim --param nonsense=1");
  CHECK(o.exit_code != 0);
}

namespace {

/// A log of a robot standing still with `poles` poles in view (exact observations), `scans`
/// scans, truth at every scan and the true map: the smallest input that fills a map.
std::string standing_log(int poles, int scans, bool truth = true) {
  std::string text = "meta,world,standing still\n";
  std::vector<std::pair<double, double>> rb;  // range, bearing
  for (int k = 0; k < poles; ++k) {
    const bool inner = k % 2 == 0;
    const int i = k / 2;
    rb.push_back({inner ? 3.0 : 5.5, -1.2 + 0.2 * i + (inner ? 0.0 : 0.1)});
  }
  char line[160];
  for (int k = 0; k < poles; ++k) {
    std::snprintf(line, sizeof line, "landmark,%d,%.9f,%.9f\n", k,
                  rb[k].first * std::cos(rb[k].second), rb[k].first * std::sin(rb[k].second));
    text += line;
  }
  for (int s = 1; s <= scans; ++s) {
    const double t = 0.1 * s;
    std::snprintf(line, sizeof line, "odom,%.6f,0,0\n", t);
    text += line;
    if (truth) {
      std::snprintf(line, sizeof line, "truth,%.6f,0,0,0\n", t);
      text += line;
    }
    for (const auto& o : rb) {
      std::snprintf(line, sizeof line, "obs,%.6f,%.9f,%.9f\n", t, o.first, o.second);
      text += line;
    }
  }
  return text;
}

std::string last_json(const Outcome& o) {
  const size_t last = o.output.rfind("\n{");
  return last == std::string::npos ? std::string() : o.output.substr(last + 1);
}

bool has(const std::string& text, const std::string& what) {
  return text.find(what) != std::string::npos;
}

/// The last line of the output, parsed (the --json contract).
nlohmann::json last_json_object(const Outcome& o) {
  const size_t end = o.output.find_last_not_of('\n');
  const size_t start = o.output.rfind('\n', end);
  return nlohmann::json::parse(o.output.substr(start == std::string::npos ? 0 : start + 1));
}

std::string suite_world(const std::string& file) {
  return std::string(POLESLAM_SUITE_DIR) + "/" + file;
}

/// A one-world suite file (absolute world path), with a goal nothing meets.
std::string tiny_suite(const std::string& name, const std::string& world,
                       const std::string& simulator) {
  return temp_file(name,
                   "name: tiny\nseeds: 1-2\nparticles: 40\nnoise_scales: [1]\nworlds:\n"
                   "  - world: " +
                       suite_world(world) + "\n    simulator: " + simulator +
                       "\n    goals: [{score: pose_rmse_m, max: 1.0e-9}]\n");
}

}  // namespace

TEST_CASE("poleslam --help documents the exit codes") {
  const Outcome o = run("--help");
  CHECK(o.exit_code == 0);
  CHECK(has(o.output, "exit codes: 0 ok"));
  CHECK(has(o.output, "3 the run completed but no"));
  CHECK(has(run("replay --help").output, "exit codes"));
}

TEST_CASE("--param: every setting reaches the filter configuration under its own name") {
  std::string args = "config --yaml";
  std::vector<std::string> expected;
  for (const poleslam::estimator::Setting* s = poleslam::estimator::settings_begin();
       s != poleslam::estimator::settings_end(); ++s) {
    const std::string v = poleslam::test::setting_text(*s, poleslam::test::non_default_value(*s));
    args += " --param " + std::string(s->name) + "=" + v;
    expected.push_back("\n  " + std::string(s->name) + ": " + v + "\n");
  }
  const Outcome o = run(args);
  REQUIRE_MESSAGE(o.exit_code == 0, o.output);
  for (const std::string& e : expected) CHECK_MESSAGE(has(o.output, e), e);
}

TEST_CASE("config --yaml is a file that --config reads back to the same settings") {
  const Outcome a = run("config --yaml --param sigma_range_m=0.02 --mode thesis --particles 77");
  REQUIRE(a.exit_code == 0);
  CHECK(has(a.output, "\n  particles: 77\n"));
  const std::string path = temp_file("settings.yaml", a.output);
  const Outcome b = run("config --yaml --config " + path);
  REQUIRE_MESSAGE(b.exit_code == 0, b.output);
  CHECK(b.output == a.output);
  // --param wins over --config, shorthands over both.
  const Outcome c = run("config --config " + path + " --param particles=5 --particles 6");
  REQUIRE(c.exit_code == 0);
  CHECK(has(c.output, "  particles                    6 "));
  CHECK(has(c.output, "  sigma_range_m                0.02 m"));
  std::remove(path.c_str());
}

TEST_CASE("a misspelled setting fails in --param, in a log's param line and in --config") {
  Outcome o = run("sim --param track_m=0.5");
  CHECK(o.exit_code == 2);
  CHECK(has(o.output, "--param 'track_m=0.5': unknown setting 'track_m'"));
  CHECK(has(o.output, "did you mean 'track_width_m'"));

  const std::string log = temp_file("misspelled.log", "odom,0.1,0,0\nparam,track_m,0.5\n");
  o = run("replay " + log);
  CHECK(o.exit_code == 1);
  CHECK(has(o.output, log + ":2: param: unknown setting 'track_m'"));
  CHECK(has(o.output, "did you mean 'track_width_m'"));

  const std::string yaml =
      temp_file("misspelled.yaml", "filter:\n  sigma_range_m: 0.02\n  trak_width_m: 0.5\n");
  o = run("replay " + poleslam::test::data_path("golden/lab_short.log") + " --config " + yaml);
  CHECK(o.exit_code == 2);
  CHECK(has(o.output, yaml + ":3:3: unknown setting 'trak_width_m'"));
  CHECK(has(o.output, "did you mean 'track_width_m'"));
  o = run("sim --config " + yaml);
  CHECK(o.exit_code == 2);
  CHECK(has(o.output, yaml + ":3:3:"));
  std::remove(log.c_str());
  std::remove(yaml.c_str());
}

TEST_CASE("out-of-range values fail naming the range, in options and files alike") {
  Outcome o = run("sim --param resample_neff_ratio=1.5");
  CHECK(o.exit_code == 2);
  CHECK(has(o.output, "[0, 1]"));
  o = run("sim --particles 0");
  CHECK(o.exit_code == 2);
  CHECK(has(o.output, "--particles 0: particles: 0 is out of range, valid: [1, 4194304]"));
  o = run("replay /dev/null --mode fastslam3");
  CHECK(o.exit_code == 2);
  CHECK(has(o.output, "thesis | fastslam1 | fastslam2"));
  const std::string log = temp_file("range.log", "param,fov_rad,7\n");
  o = run("replay " + log);
  CHECK(o.exit_code == 1);
  CHECK(has(o.output, log + ":1: param: fov_rad: 7 rad is out of range, valid: (0, 6.2832] rad"));
  std::remove(log.c_str());
  // Each in range, together not (validate()'s cross-field rule).
  o = run("sim --param min_range_m=9");
  CHECK(o.exit_code == 2);
  CHECK(has(o.output, "max_range_m: must be > min_range_m"));
}

TEST_CASE("a run that scores no pose says so, has null scores and exits 3") {
  // Motion and truth but no scan: nothing to pair (the "pose RMSE 0.0000 m").
  std::string text = "landmark,1,2,0\n";
  for (int i = 1; i <= 20; ++i) {
    text += "odom," + std::to_string(0.1 * i) + ",0.01,0.01\ntruth," + std::to_string(0.1 * i) +
            ",0,0,0\n";
  }
  const std::string motion_only = temp_file("motion_only.log", text);
  Outcome o = run("replay " + motion_only + " --particles 50 --json");
  CHECK(o.exit_code == 3);
  CHECK_FALSE(has(o.output, "pose RMSE 0.0000"));
  CHECK(has(o.output, "pose NOT SCORED: no estimate lies within the truth's time span"));
  std::string j = last_json(o);
  CHECK(has(j, "\"pose_rmse_m\":null"));
  CHECK(has(j, "\"pose_scored\":false"));
  CHECK(has(j, "\"mean_step_us\":null"));
  // Scans but no truth, no true map.
  const std::string no_truth = temp_file("no_truth.log", standing_log(5, 10, false));
  o = run("replay " + no_truth + " --particles 50 --json");
  CHECK(o.exit_code == 3);
  CHECK(has(o.output, "pose NOT SCORED: the input has no truth poses"));
  j = last_json(o);
  CHECK(has(j, "\"pose_rmse_m\":null"));
  CHECK(has(j, "\"heading_rmse_rad\":null"));
  // The map is scored against the landmark records; a map with no truth is null too.
  CHECK(has(j, "\"map_scored\":true"));
  CHECK(has(j, "\"map_rmse_aligned_m\":null"));
  const std::string no_map = temp_file("no_map.log", "odom,0.1,0,0\ntruth,0.1,0,0,0\nscan,0.1,0\n");
  o = run("replay " + no_map + " --particles 50 --json");
  CHECK(o.exit_code == 0);
  CHECK(has(o.output, "map NOT SCORED: the input has no true landmarks"));
  j = last_json(o);
  CHECK(has(j, "\"map_rmse_m\":null"));
  CHECK(has(j, "\"landmarks_found\":null"));
  std::remove(motion_only.c_str());
  std::remove(no_truth.c_str());
  std::remove(no_map.c_str());
}

TEST_CASE("a saturated map is reported: a warning with the count, and the JSON counters") {
  // 25 distinct poles in view and 20 slots per particle.
  REQUIRE(poleslam::estimator::kMaxLandmarks < 25);
  const std::string log = temp_file("saturated.log", standing_log(25, 8));
  Outcome o = run("replay " + log + " --particles 50 --param map_full_policy=drop --json");
  REQUIRE_MESSAGE(o.exit_code == 0, o.output);
  const size_t w = o.output.find("poleslam replay: warning: the map is full: ");
  REQUIRE_MESSAGE(w != std::string::npos, o.output);
  const long long drops = std::atoll(o.output.c_str() + w + 43);
  CHECK(drops > 0);
  const std::string j = last_json(o);
  CHECK(has(j, "\"map_full_drops\":" + std::to_string(drops)));
  CHECK(has(o.output, "map full: " + std::to_string(drops) + " dropped"));
  // Room for every pole: no warning.
  const std::string small = temp_file("small.log", standing_log(10, 8));
  o = run("replay " + small + " --particles 50 --param map_full_policy=drop");
  CHECK(o.exit_code == 0);
  CHECK_FALSE(has(o.output, "the map is full"));
  std::remove(log.c_str());
  std::remove(small.c_str());
}

TEST_CASE("a scan with more observations than fit is counted and warned about") {
  const int n = poleslam::estimator::kMaxObservations + 8;
  const std::string log = temp_file("overfull.log", standing_log(n, 3));
  const Outcome o = run("replay " + log + " --particles 50 --json");
  REQUIRE_MESSAGE(o.exit_code == 0, o.output);
  CHECK(has(o.output, "warning: 3 scans had more than " +
                          std::to_string(poleslam::estimator::kMaxObservations) +
                          " observations (first at t=0.100000 s); 24 observations were dropped"));
  const std::string j = last_json(o);
  CHECK(has(j, "\"dropped_observations\":24"));
  CHECK(has(j, "\"overfull_scans\":3"));
  std::remove(log.c_str());
}

TEST_CASE("map scores: only landmarks ever in view; --match-radius moves what counts as found") {
  // Six poles seen from the origin, plus one 50 m away (beyond the default 8 m range: never in
  // view) and one true pole that the observations put 0.5 m off (found only with a wider radius).
  std::string text = standing_log(6, 20);
  text += "landmark,50,50,0\n";
  const std::string log = temp_file("in_view.log", text);
  Outcome o = run("replay " + log + " --particles 50 --json");
  REQUIRE(o.exit_code == 0);
  CHECK(has(o.output, "1 more true landmarks never in the sensor's view: not scored"));
  std::string j = last_json(o);
  CHECK(has(j, "\"landmarks_true\":7"));
  CHECK(has(j, "\"landmarks_never_in_view\":1"));
  CHECK(has(j, "\"landmarks_found\":6"));
  CHECK(has(j, "\"match_radius_m\":0.3"));
  // A true pole 0.5 m from what is seen: missed and spurious at 0.3 m, found at 1 m.
  std::string shifted = standing_log(6, 20);
  const std::string first = "landmark,0,";
  const size_t at = shifted.find(first);
  REQUIRE(at != std::string::npos);
  const size_t comma = shifted.find(',', at + first.size());
  const double x0 = std::stod(shifted.substr(at + first.size(), comma - at - first.size()));
  shifted.replace(at + first.size(), comma - at - first.size(), std::to_string(x0 + 0.5));
  const std::string off = temp_file("off.log", shifted);
  j = last_json(run("replay " + off + " --particles 50 --json"));
  CHECK(has(j, "\"landmarks_found\":5"));
  j = last_json(run("replay " + off + " --particles 50 --json --match-radius 1"));
  CHECK(has(j, "\"landmarks_found\":6"));
  o = run("replay " + off + " --match-radius -1");
  CHECK(o.exit_code == 2);
  CHECK(has(o.output, "--match-radius: must be a positive number of metres"));
  // Every option CLI11 refuses exits with the documented usage code (was CLI11's 105, 109).
  CHECK(run("replay " + off + " --backend gpu").exit_code == 2);
  CHECK(run("sim --no-such-flag").exit_code == 2);
  CHECK(run("replay --help").exit_code == 0);
  std::remove(log.c_str());
  std::remove(off.c_str());
}

TEST_CASE("every counter is in the JSON and in the text report") {
  const Outcome o =
      run("replay " + poleslam::test::data_path("golden/lab_short.log") + " --particles 50 --json");
  REQUIRE(o.exit_code == 0);
  const std::string j = last_json(o);
  for (const char* key :
       {"\"filter\":", "\"runner\":", "\"log\":", "\"predictions\"", "\"updates\"",
        "\"rejected_observations\"", "\"map_full_evictions\"", "\"motion_steps\"",
        "\"overfull_scans\"", "\"lines\"", "\"params\"", "\"metas\"", "\"settings\":"}) {
    CHECK_MESSAGE(has(j, key), key);
  }
  for (const char* text :
       {"counters: filter ", "rejected observations", "counters: runner ", "counters: log "}) {
    CHECK_MESSAGE(has(o.output, text), text);
  }
  const Outcome s = run("sim --particles 30 --json");
  REQUIRE(s.exit_code == 0);
  CHECK(has(last_json(s), "\"extraction\":"));
  CHECK(has(s.output, "counters: extraction "));
}

TEST_CASE("sim --write-log: settings as param lines, information as meta; replay agrees") {
  const std::string path = "/tmp/poleslam_test_cli_" + std::to_string(::getpid()) + "_sim.log";
  const Outcome a = run("sim --particles 40 --write-log " + path + " --json");
  REQUIRE(a.exit_code == 0);
  std::ifstream f(path);
  std::stringstream text;
  text << f.rdbuf();
  CHECK(has(text.str(), "\nmeta,world,lab_hall\n"));
  CHECK(has(text.str(), "\nmeta,seed,1\n"));
  CHECK(has(text.str(), "\nparam,wheel_radius_m,0.1\n"));
  CHECK_FALSE(has(text.str(), "param,world"));
  const Outcome b = run("replay " + path + " --particles 40 --json");
  REQUIRE(b.exit_code == 0);
  // Same settings, same inputs: the same estimate.
  const std::string ja = last_json(a), jb = last_json(b);
  const auto field = [](const std::string& j, const std::string& key) {
    const size_t at = j.find("\"" + key + "\":");
    return at == std::string::npos ? std::string() : j.substr(at, j.find(',', at) - at);
  };
  const auto settings = [](const std::string& j) {
    const size_t at = j.find("\"settings\":{");
    return at == std::string::npos ? std::string() : j.substr(at, j.find('}', at) - at);
  };
  CHECK(!settings(ja).empty());
  CHECK(settings(ja) == settings(jb));
  CHECK(!field(ja, "neff_final").empty());
  CHECK(field(ja, "neff_final") == field(jb, "neff_final"));
  CHECK(field(ja, "map_rmse_m") == field(jb, "map_rmse_m"));
  std::remove(path.c_str());
}

TEST_CASE("eval: a bad suite file, seed list or parameter is a usage error naming it") {
  Outcome o = run("eval --suite /nonexistent/suite.yaml");
  CHECK(o.exit_code == 2);
  CHECK(o.output.find("/nonexistent/suite.yaml") != std::string::npos);
  const std::string typo = temp_file("typo.yaml", "seeds: 1\nworld:\n  - {}\n");
  o = run("eval --suite " + typo);
  CHECK(o.exit_code == 2);
  CHECK(o.output.find("typo.yaml:2") != std::string::npos);
  CHECK(o.output.find("unknown key 'world'") != std::string::npos);
  const std::string ok = tiny_suite("ok.yaml", "offset_slip.yaml", "features");
  o = run("eval --suite " + ok + " --seeds 5-1");
  CHECK(o.exit_code == 2);
  CHECK(o.output.find("--seeds") != std::string::npos);
  o = run("eval --suite " + ok + " --noise-scale 0");
  CHECK(o.exit_code == 2);
  o = run("eval --suite " + ok + " --mode fastslam3");
  CHECK(o.exit_code == 2);
  CHECK(o.output.find("fastslam3") != std::string::npos);
  o = run("eval --suite " + ok + " --param no_such_setting=1");
  CHECK(o.exit_code == 2);
  CHECK(o.output.find("no_such_setting") != std::string::npos);
  o = run("eval --suite " + ok + " --config /nonexistent/filter.yaml");
  CHECK(o.exit_code == 2);
  CHECK(o.output.find("/nonexistent/filter.yaml") != std::string::npos);
  std::remove(typo.c_str());
  std::remove(ok.c_str());
}

TEST_CASE("eval: a failed goal fails the command; --no-goals only reports; --json has every run") {
  const std::string suite = tiny_suite("goals.yaml", "offset_slip.yaml", "features");
  Outcome o = run("eval --suite " + suite + " --threads 2 --json");
  CHECK(o.exit_code == 1);
  CHECK(o.output.find("FAIL        offset_slip/features") != std::string::npos);
  nlohmann::json j = last_json_object(o);
  CHECK(j["passed"] == false);
  REQUIRE(j["runs"].size() == 2);
  CHECK(j["runs"][1]["seed"] == 2);
  CHECK(j["runs"][0]["scores"]["scored_poses"].get<double>() > 1000);
  REQUIRE(j["goals"].size() == 1);
  CHECK(j["goals"][0]["outcome"] == "fail");
  o = run("eval --suite " + suite + " --no-goals --particles 30 --json");
  CHECK(o.exit_code == 0);
  j = last_json_object(o);
  CHECK(j["passed"] == true);
  CHECK(j["goals"].empty());
  CHECK(j["particles"] == 30);
  std::remove(suite.c_str());
}

TEST_CASE("featsim writes a log that replay scores as eval does in-process") {
  // A world with the scanner 0.49 m ahead: the log's mount_* lines tell replay where it sits.
  const std::string log = temp_file("featsim.log", "");
  Outcome o = run("featsim --world " + suite_world("offset_slip.yaml") + " --seed 2 --write-log " +
                  log + " --json");
  REQUIRE(o.exit_code == 0);
  nlohmann::json j = last_json_object(o);
  CHECK(j["scans"].get<int>() > 1000);
  CHECK(j["poles_in_view"].get<double>() > 1000);
  o = run("replay " + log + " --seed 2 --particles 40 --json");
  REQUIRE(o.exit_code == 0);
  const nlohmann::json replayed = last_json_object(o);
  const std::string suite = tiny_suite("featsim_suite.yaml", "offset_slip.yaml", "features");
  o = run("eval --suite " + suite + " --seeds 2 --no-goals --json");
  REQUIRE(o.exit_code == 0);
  const nlohmann::json evaluated = last_json_object(o)["runs"][0]["scores"];
  // The same filter run: the same map; the log's truth has 12 significant digits, so the pose
  // scores agree to ~1e-12.
  for (const std::string key : {"landmarks_found", "landmarks_spurious", "scored_poses"}) {
    CAPTURE(key);
    CHECK(replayed[key].get<double>() == evaluated[key].get<double>());
  }
  for (const std::string key : {"pose_rmse_m", "map_rmse_m"}) {
    CAPTURE(key);
    CHECK(replayed[key].get<double>() ==
          doctest::Approx(evaluated[key].get<double>()).epsilon(1e-9).scale(0.0));
  }
  std::remove(log.c_str());
  std::remove(suite.c_str());
}

TEST_CASE("eval on the beam simulator runs the loop `sim` runs") {
  // The 43-pole site: more poles than slots, so the reported map is the site map.
  const std::string suite = tiny_suite("beam_suite.yaml", "site_43.yaml", "beam");
  Outcome o = run("eval --suite " + suite + " --seeds 1 --no-goals --json");
  REQUIRE(o.exit_code == 0);
  const nlohmann::json run0 = last_json_object(o)["runs"][0];
  char range[32], bearing[32];
  std::snprintf(range, sizeof(range), "%.9g", run0["sigma_range_m"].get<double>());
  std::snprintf(bearing, sizeof(bearing), "%.9g", run0["sigma_bearing_rad"].get<double>());
  o = run("sim --world " + suite_world("site_43.yaml") +
          " --seed 1 --particles 40 --param sigma_range_m=" + range +
          " --param sigma_bearing_rad=" + bearing + " --json");
  REQUIRE(o.exit_code == 0);
  const nlohmann::json simulated = last_json_object(o);
  for (const std::string key :
       {"pose_rmse_m", "map_rmse_m", "landmarks_found", "landmarks_estimated", "scored_poses"}) {
    CAPTURE(key);
    CHECK(simulated[key].get<double>() == run0["scores"][key].get<double>());
  }
  std::remove(suite.c_str());
}

TEST_CASE("sim --save-map, then --localise-map tracks on it; damaged maps and bad options fail") {
  const std::string map = temp_file("localise.map", "");
  const Outcome save = run("sim --save-map " + map);
  REQUIRE_MESSAGE(save.exit_code == 0, save.output);
  std::ifstream in(map);
  std::stringstream text;
  text << in.rdbuf();
  REQUIRE(text.str().rfind("poleslam-map,1\n", 0) == 0);

  const Outcome loc = run("sim --seed 2 --localise-map " + map + " --json");
  REQUIRE_MESSAGE(loc.exit_code == 0, loc.output);
  const nlohmann::json j = nlohmann::json::parse(poleslam::test::last_line(loc.output));
  CHECK(j["mode"] == "localisation");
  CHECK(j["localisation"]["converged"] == true);
  CHECK(j["localisation"]["map_poles"] == 16);
  CHECK(j["pose_rmse_m"].get<double>() < 0.02);
  CHECK(j["landmarks_found"] == 16);  // the map score is the given map's

  // One digit changed: the checksum no longer matches, the run refuses the map.
  std::string damaged = text.str();
  const size_t pole = damaged.find("\npole,");
  REQUIRE(pole != std::string::npos);
  const size_t digit = damaged.find_first_of("123456789", pole + 8);
  damaged[digit] = damaged[digit] == '9' ? '8' : static_cast<char>(damaged[digit] + 1);
  const std::string bad = temp_file("damaged.map", damaged);
  const Outcome refused = run("sim --localise-map " + bad);
  CHECK(refused.exit_code == 1);
  CHECK(refused.output.find("checksum") != std::string::npos);
  CHECK(run("sim --localise-map /nonexistent/site.map").exit_code == 1);
  CHECK(run("sim --global").exit_code == 2);
  // The localiser weighs on the GPU with --backend cuda: without one (or without CUDA in the
  // build) the run fails before it starts, saying why; with one it runs.
  const Outcome gpu = run("sim --localise-map " + map + " --backend cuda --particles 200");
  if (gpu.exit_code != 0) {
    CHECK(gpu.exit_code == 1);
    CHECK((gpu.output.find("CUDA") != std::string::npos));
  }
  CHECK(run("replay x.log --localise-map " + map + " --dead-reckoning").exit_code == 2);
  std::remove(map.c_str());
  std::remove(bad.c_str());
}
