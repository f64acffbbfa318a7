// Text log: round trip, scan grouping, and every malformed-line error with its line number.
#include <doctest/doctest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "estimator/config_table.hpp"
#include "logio/log.hpp"
#include "setting_samples.hpp"

using namespace poleslam;
using namespace poleslam::logio;

namespace {

std::vector<Record> read_all(const std::string& text, std::string* error, ReadStatus* last,
                             ReaderOptions opt = {}, ReaderStats* stats = nullptr) {
  std::istringstream in(text);
  LogReader r;
  r.open_stream(&in, "mem.log", opt);
  std::vector<Record> out;
  Record rec;
  ReadStatus s;
  while ((s = r.next(&rec, error)) == ReadStatus::kRecord) out.push_back(rec);
  *last = s;
  if (stats) *stats = r.stats();
  return out;
}

/// Reads `text`; expects an error at `line` containing `what`.
void expect_error(const std::string& text, int line, const std::string& what) {
  CAPTURE(text);
  std::string err;
  ReadStatus last;
  read_all(text, &err, &last);
  REQUIRE(last == ReadStatus::kError);
  CHECK_MESSAGE(err.find("mem.log:" + std::to_string(line) + ":") == 0, err);
  CHECK_MESSAGE(err.find(what) != std::string::npos, err);
}

}  // namespace

TEST_CASE("round trip: the writer's output reads back into the same records") {
  std::ostringstream os;
  LogWriter w(&os);
  w.comment("simulated run\nsecond line");
  w.meta("world", "lab_hall, twice");
  w.landmark(1, 1.3, 1.5);
  w.landmark(16, 12.0, -6.25);
  w.truth(0.0, 4.0, 3.0, 0.0);
  w.odom(0.02, 0.0015339807878856412, -0.0030679615757712823);
  w.twist(0.04, 0.25, -0.125);
  estimator::Scan s;
  s.count = 2;
  s.obs[0] = {2.3456789f, -0.7853982f, -1};
  s.obs[1] = {7.9f, 1.5707964f, 12};
  w.scan(0.1, s);
  estimator::Scan empty;
  empty.count = 0;
  w.scan(0.2, empty);
  w.truth(123456.789012, -1.0 / 3.0, 2.0 / 3.0, -3.14159265);
  REQUIRE(w.ok());

  const std::string text = os.str();
  CHECK(text.find("# simulated run second line\n") == 0);
  CHECK(text.find("obs,0.100000,") != std::string::npos);
  CHECK(text.find("scan,0.200000,0\n") != std::string::npos);

  std::string err;
  ReadStatus last;
  ReaderStats st;
  const auto recs = read_all(text, &err, &last, {}, &st);
  REQUIRE_MESSAGE(last == ReadStatus::kEnd, err);
  REQUIRE(recs.size() == 9);
  CHECK(recs[0].type == RecordType::kMeta);
  CHECK(recs[0].meta.key == "world");
  CHECK(recs[0].meta.value == "lab_hall, twice");
  CHECK(recs[1].landmark.id == 1);
  CHECK(recs[1].landmark.x_m == doctest::Approx(1.3));
  CHECK(recs[2].landmark.y_m == doctest::Approx(-6.25));
  CHECK(recs[3].type == RecordType::kTruth);
  CHECK(recs[3].line == 5);
  CHECK(recs[4].type == RecordType::kOdom);
  CHECK(recs[4].odom.t_s == doctest::Approx(0.02));
  CHECK(recs[4].odom.left_rad == doctest::Approx(0.0015339807878856412).epsilon(1e-11));
  CHECK(recs[4].odom.right_rad == doctest::Approx(-0.0030679615757712823).epsilon(1e-11));
  CHECK(recs[5].type == RecordType::kTwist);
  CHECK(recs[5].twist.v_mps == 0.25);
  CHECK(recs[5].twist.omega_radps == -0.125);
  REQUIRE(recs[6].type == RecordType::kScan);
  CHECK(recs[6].scan.stamp_us == 100000);
  REQUIRE(recs[6].scan.count == 2);
  CHECK(recs[6].scan.obs[0].range_m == s.obs[0].range_m);  // floats bit-exact
  CHECK(recs[6].scan.obs[0].bearing_rad == s.obs[0].bearing_rad);
  CHECK(recs[6].scan.obs[0].known_id == -1);
  CHECK(recs[6].scan.obs[1].known_id == 12);
  REQUIRE(recs[7].type == RecordType::kScan);
  CHECK(recs[7].scan.count == 0);
  CHECK(recs[7].scan.stamp_us == 200000);
  CHECK(recs[8].truth.t_s == doctest::Approx(123456.789012).epsilon(1e-15));
  CHECK(recs[8].truth.x_m == doctest::Approx(-1.0 / 3.0).epsilon(1e-11));
  CHECK(st.scans == 2);
  CHECK(st.observations == 2);
  CHECK(st.comments == 1);
  CHECK(st.metas == 1);
}

TEST_CASE("gyro records: written, read back, counted; their own clock beside the motion records") {
  std::ostringstream os;
  LogWriter w(&os);
  w.twist(0.0, 0.5, 0.0);
  w.gyro(0.0, -0.0123456789012);  // the same t as a motion record: a different stream
  w.gyro(0.01, 0.25);
  w.twist(0.02, 0.5, 0.0);
  REQUIRE(w.ok());
  CHECK(os.str().find("gyro,0.010000,0.25\n") != std::string::npos);
  std::string err;
  ReadStatus last;
  ReaderStats st;
  const auto recs = read_all(os.str(), &err, &last, {}, &st);
  REQUIRE_MESSAGE(last == ReadStatus::kEnd, err);
  REQUIRE(recs.size() == 4);
  CHECK(recs[1].type == RecordType::kGyro);
  CHECK(recs[1].gyro.t_s == 0.0);
  CHECK(recs[1].gyro.omega_radps == doctest::Approx(-0.0123456789012).epsilon(1e-11));
  CHECK(recs[2].gyro.t_s == doctest::Approx(0.01));
  CHECK(recs[2].gyro.omega_radps == 0.25);
  CHECK(st.gyros == 2);
}

TEST_CASE("grouping: consecutive obs lines with one t form one scan; the next t starts another") {
  const std::string text =
      "obs,1.0,2.0,0.1\n"
      "obs,1.000000,3.0,0.2\n"
      "obs,1.1,4.0,0.3\n"
      "odom,1.1,0.1,0.1\n"
      "obs,1.2,5.0,0.4\n";
  std::string err;
  ReadStatus last;
  const auto recs = read_all(text, &err, &last);
  REQUIRE_MESSAGE(last == ReadStatus::kEnd, err);
  REQUIRE(recs.size() == 4);
  CHECK(recs[0].scan.count == 2);
  CHECK(recs[0].line == 1);
  CHECK(recs[0].scan.obs[1].range_m == 3.0f);
  CHECK(recs[1].scan.count == 1);
  CHECK(recs[1].line == 3);
  CHECK(recs[2].type == RecordType::kOdom);
  CHECK(recs[3].scan.count == 1);  // the final scan is emitted at end of file
  CHECK(recs[3].scan.stamp_us == 1200000);
}

TEST_CASE("blank lines, comments, CRLF and spaces around fields are accepted") {
  const std::string text =
      "# header\r\n\r\n  odom , 0.5 , 1e-3 , -2E-3 \r\n   # indented comment\n";
  std::string err;
  ReadStatus last;
  const auto recs = read_all(text, &err, &last);
  REQUIRE_MESSAGE(last == ReadStatus::kEnd, err);
  REQUIRE(recs.size() == 1);
  CHECK(recs[0].line == 3);
  CHECK(recs[0].odom.left_rad == doctest::Approx(1e-3));
  CHECK(recs[0].odom.right_rad == doctest::Approx(-2e-3));
}

TEST_CASE("too many observations in one scan: dropped and counted, or an error when asked") {
  std::string text;
  const int n = poleslam::estimator::kMaxObservations + 3;
  for (int i = 0; i < n; ++i) text += "obs,2.0," + std::to_string(1.0 + i) + ",0.0\n";
  text += "odom,2.1,0,0\n";
  std::string err;
  ReadStatus last;
  ReaderStats st;
  auto recs = read_all(text, &err, &last, {}, &st);
  REQUIRE(last == ReadStatus::kEnd);
  REQUIRE(recs.size() == 2);
  CHECK(recs[0].scan.count == poleslam::estimator::kMaxObservations);
  CHECK(recs[0].scan_dropped == 3);
  CHECK(st.dropped_observations == 3);
  CHECK(st.overfull_scans == 1);
  CHECK(recs[0].scan.obs[0].range_m == 1.0f);  // the first ones are kept

  ReaderOptions strict;
  strict.overflow_is_error = true;
  recs = read_all(text, &err, &last, strict);
  REQUIRE(last == ReadStatus::kError);
  CHECK(err.find("mem.log:" + std::to_string(poleslam::estimator::kMaxObservations + 1) + ":") ==
        0);
  CHECK(err.find("observations in one scan") != std::string::npos);
}

TEST_CASE("malformed lines: each error names the file and the line") {
  expect_error("odom,0,0,0\nbogus,1,2\n", 2, "unknown record type 'bogus'");
  expect_error("\n\nodom,0,0\n", 3, "expected 4 fields");
  expect_error("odom,0,0,0,0\n", 1, "expected 4 fields");
  expect_error("twist,0,1\n", 1, "expected 4 fields");
  expect_error("truth,0,1,2\n", 1, "expected 5 fields");
  expect_error("landmark,1,2\n", 1, "expected 4 fields");
  expect_error("obs,0,1\n", 1, "expected 4 or 5 fields");
  expect_error("obs,0,1,2,3,4\n", 1, "expected 4 or 5 fields");
  expect_error("param,name\n", 1, "param");
  expect_error("param,,x\n", 1, "empty name");
  expect_error("meta,key\n", 1, "meta");
  expect_error("meta,,x\n", 1, "empty name");
  expect_error("odom,0,abc,0\n", 1, "'abc' is not a number");
  expect_error("odom,0,1.5x,0\n", 1, "is not a number");
  expect_error("odom,0,,0\n", 1, "empty field 'left_rad'");
  expect_error("odom,0,nan,0\n", 1, "not finite");
  expect_error("twist,0,1,inf\n", 1, "not finite");
  expect_error("truth,0,0,-Infinity,0\n", 1, "not finite");
  expect_error("obs,0,NaN,0\n", 1, "not finite");
  expect_error("odom,-1,0,0\n", 1, "t must be >= 0");
  expect_error("odom,1,0,0\nodom,0.5,0,0\n", 2, "time goes backwards");
  expect_error("truth,1,0,0,0\nodom,0.999999,0,0\n", 2, "time goes backwards");
  expect_error("odom,1,0,0\nodom,1,0,0\n", 2, "motion record time does not increase");
  expect_error("odom,1,0,0\ntwist,1,0,0\n", 2, "motion record time does not increase");
  expect_error("truth,1,0,0,0\ntruth,1,0,0,0\n", 2, "truth time does not increase");
  expect_error("gyro,0\n", 1, "expected 3 fields (gyro,t,omega_radps)");
  expect_error("gyro,0,1,2\n", 1, "expected 3 fields");
  expect_error("gyro,0,nan\n", 1, "not finite");
  expect_error("gyro,1,0\ngyro,1,0\n", 2, "gyro time does not increase");
  // One scan's obs lines separated by another record: a second scan at the same t.
  expect_error("obs,1,2,0\nodom,1,0,0\nobs,1,3,0\n", 3, "scan time does not increase");
  expect_error("scan,1,0\nscan,1,0\n", 2, "scan time does not increase");
  expect_error("obs,1,2,0\nscan,1,0\n", 2, "scan time does not increase");
  expect_error("scan,1,3\n", 1, "empty-scan marker");
  expect_error("obs,1,-2,0\n", 1, "range_m must be > 0");
  expect_error("obs,1,0,0\n", 1, "range_m must be > 0");
  expect_error("obs,1,2,90\n", 1, "degrees");
  expect_error("obs,1,2,0,x\n", 1, "is not an integer");
  expect_error("obs,1,2,0,-4\n", 1, "out of range");
  expect_error("obs,1,2,0,1.5\n", 1, "is not an integer");
  expect_error("landmark,abc,1,2\n", 1, "is not an integer");
  expect_error(std::string("odom,0,0,0\nod\0m,1,0,0\n", 22), 2, "NUL");
}

TEST_CASE("the reader stays in error and reports the same message") {
  std::istringstream in("odom,0,0,0\nfoo\nodom,1,0,0\n");
  LogReader r;
  r.open_stream(&in, "x.log");
  Record rec;
  std::string err;
  CHECK(r.next(&rec, &err) == ReadStatus::kRecord);
  CHECK(r.next(&rec, &err) == ReadStatus::kError);
  const std::string first = err;
  CHECK(r.next(&rec, &err) == ReadStatus::kError);
  CHECK(err == first);
  CHECK(err.find("x.log:2:") == 0);
}

TEST_CASE("open: a missing file is an error naming it; files round trip through disk") {
  LogReader r;
  std::string err;
  CHECK_FALSE(r.open("/nonexistent/dir/run.log", &err));
  CHECK(err.find("/nonexistent/dir/run.log") == 0);
  Record rec;
  CHECK(r.next(&rec, &err) == ReadStatus::kError);

  char path[] = "/tmp/poleslam_logio_XXXXXX";
  const int fd = mkstemp(path);
  REQUIRE(fd >= 0);
  {
    std::ofstream f(path);
    LogWriter w(&f);
    w.odom(0.02, 0.1, 0.2);
    w.truth(0.02, 1, 2, 3);
  }
  LogReader r2;
  REQUIRE(r2.open(path, &err));
  REQUIRE(r2.next(&rec, &err) == ReadStatus::kRecord);
  CHECK(rec.odom.right_rad == doctest::Approx(0.2));
  REQUIRE(r2.next(&rec, &err) == ReadStatus::kRecord);
  CHECK(rec.truth.theta_rad == doctest::Approx(3));
  CHECK(r2.next(&rec, &err) == ReadStatus::kEnd);
  std::remove(path);
}

TEST_CASE("seconds_to_us rounds to the nearest microsecond") {
  CHECK(seconds_to_us(0.1) == 100000);
  CHECK(seconds_to_us(1.0000004) == 1000000);
  CHECK(seconds_to_us(1.0000006) == 1000001);
  CHECK(seconds_to_us(-3.0) == 0);
  CHECK(us_to_seconds(2500000) == doctest::Approx(2.5));
}

TEST_CASE("mutated lines never crash the reader; every error names a line of the input") {
  std::ostringstream os;
  LogWriter w(&os);
  w.meta("world", "x");
  w.param("sigma_range_m", "0.02");
  w.landmark(3, 1.0, 2.0);
  for (int i = 1; i <= 40; ++i) {
    w.odom(0.02 * i, 0.001 * i, -0.002 * i);
    w.truth(0.02 * i, i, -i, 0.1 * i);
    if (i % 5 == 0) {
      estimator::Scan s;
      s.count = i % 10 == 0 ? 0 : 2;
      s.obs[0] = {1.5f, 0.25f, -1};
      s.obs[1] = {2.5f, -0.5f, 7};
      w.scan(0.02 * i, s);
    }
  }
  const std::string base = os.str();
  const int64_t lines = std::count(base.begin(), base.end(), '\n');
  const char alphabet[] = ",.-+eE0123456789nNaAiIfF #\n\r\t xyz";
  uint64_t state = 0x9E3779B97F4A7C15ull;
  auto rnd = [&]() {  // xorshift64*: deterministic, no std:: distribution
    state ^= state >> 12;
    state ^= state << 25;
    state ^= state >> 27;
    return state * 2685821657736338717ull;
  };
  int errors = 0, clean = 0;
  for (int k = 0; k < 2000; ++k) {
    std::string text = base;
    const int edits = 1 + static_cast<int>(rnd() % 4);
    for (int e = 0; e < edits; ++e) {
      const size_t pos = rnd() % text.size();
      const char c = alphabet[rnd() % (sizeof(alphabet) - 1)];
      switch (rnd() % 3) {
        case 0:
          text[pos] = c;
          break;
        case 1:
          text.insert(pos, 1, c);
          break;
        default:
          text.erase(pos, 1);
          break;
      }
    }
    std::string err;
    ReadStatus last;
    const auto recs = read_all(text, &err, &last);
    if (last == ReadStatus::kError) {
      ++errors;
      REQUIRE(err.rfind("mem.log:", 0) == 0);
      const long line = std::strtol(err.c_str() + 8, nullptr, 10);
      CHECK(line >= 1);
      CHECK(line <= lines + 8);  // insertions can add a few lines
    } else {
      ++clean;
      for (const Record& r : recs)
        if (r.type == RecordType::kScan) CHECK(r.scan.count <= estimator::kMaxObservations);
    }
  }
  CHECK(errors > 500);  // most mutations are caught
  CHECK(clean > 0);     // some (in comments, digits) are still valid logs
}

TEST_CASE("param lines: every setting reads back; the value is checked when the log is read") {
  // One line per row of the settings table, each with a non-default value.
  std::ostringstream os;
  LogWriter w(&os);
  w.meta("world", "unit test");
  for (const estimator::Setting* s = estimator::settings_begin(); s != estimator::settings_end();
       ++s) {
    w.param(s->name, test::setting_text(*s, test::non_default_value(*s)));
  }
  std::string err;
  ReadStatus last;
  ReaderStats st;
  const auto recs = read_all(os.str(), &err, &last, {}, &st);
  REQUIRE_MESSAGE(last == ReadStatus::kEnd, err);
  REQUIRE(recs.size() == static_cast<size_t>(estimator::setting_count() + 1));
  CHECK(st.params == estimator::setting_count());
  CHECK(st.metas == 1);
  for (size_t k = 1; k < recs.size(); ++k) {
    const Record& r = recs[k];
    REQUIRE(r.type == RecordType::kParam);
    REQUIRE(r.param.setting != nullptr);
    INFO(r.param.name);
    CHECK(r.param.name == r.param.setting->name);
    estimator::FilterConfig c;
    estimator::SettingError why;
    REQUIRE(estimator::set_setting(&c, r.param.name.c_str(), r.param.value.c_str(), &why) ==
            estimator::Status::kOk);
    CHECK(test::same_value(*r.param.setting, r.param.setting->get(c),
                           test::non_default_value(*r.param.setting)));
  }
}

TEST_CASE("param lines: an unknown, misspelled, repeated or out-of-range setting is an error") {
  // The case: a misspelled name used to be skipped without a word.
  expect_error("odom,0,0,0\nparam,track_m,0.5\n", 2, "unknown setting 'track_m'");
  expect_error("param,track_m,0.5\n", 1, "did you mean 'track_width_m'");
  expect_error("param,world,lab_hall\n", 1, "meta,world,VALUE");
  expect_error("param,sigma_range_m,nan\n", 1, "not a finite number");
  expect_error("param,sigma_range_m,-0.1\n", 1, "(0, +inf)");
  expect_error("param,particles,many\n", 1, "not an integer");
  expect_error("param,map_full_policy,evict\n", 1, "drop | replace_tentative | replace_stale");
  expect_error("param,sigma_range_m,0.02\nparam,sigma_range_m,0.03\n", 2,
               "set twice (first at line 1)");
  // Information that is not a setting is a meta record, free-form.
  std::string err;
  ReadStatus last;
  const auto recs = read_all("meta,world,lab_hall\nmeta,seed,7\nmeta,seed,8\n", &err, &last);
  REQUIRE(last == ReadStatus::kEnd);
  CHECK(recs.size() == 3);
}
