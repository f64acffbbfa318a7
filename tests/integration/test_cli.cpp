// The command-line contract: bad input gives a clear message and a non-zero exit, never a
// crash; --json puts one JSON object on the last line.
#include <doctest/doctest.h>

#include <cstdio>
#include <string>

#include "cli_run.hpp"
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
  const size_t last = o.output.rfind('{');
  REQUIRE(last != std::string::npos);
  const std::string j = o.output.substr(last);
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
