// TUM trajectory files: what evo and the TUM scripts read. Known poses written and read back.
#include <doctest/doctest.h>

#include <unistd.h>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "logio/tum.hpp"

using namespace poleslam::logio;

namespace {
constexpr double kPi = 3.14159265358979323846;

std::vector<TumLine> read_back(const std::string& text) {
  std::istringstream in(text);
  std::vector<TumLine> out;
  std::string err;
  REQUIRE_MESSAGE(read_tum(&in, "mem", &out, &err), err);
  return out;
}
}  // namespace

TEST_CASE("a pose heading +90 degrees is the quaternion (0, 0, sin 45, cos 45), z = 0") {
  // GIVEN one pose at (1.5, -2.25) facing +y, 2.000001 s into the run
  std::ostringstream s;
  TumWriter w(&s);
  w.pose(TumPose{2000001, 1.5, -2.25, kPi / 2});
  REQUIRE(w.ok());
  // THEN the line is "t x y z qx qy qz qw" with t to the microsecond
  CHECK(s.str().rfind("2.000001 1.500000 -2.250000 0 0 0 ", 0) == 0);
  const std::vector<TumLine> l = read_back(s.str());
  REQUIRE(l.size() == 1);
  CHECK(l[0].t_s == doctest::Approx(2.000001).epsilon(1e-12));
  CHECK(l[0].x == 1.5);
  CHECK(l[0].y == -2.25);
  CHECK(l[0].z == 0.0);
  CHECK(l[0].qx == 0.0);
  CHECK(l[0].qy == 0.0);
  CHECK(l[0].qz == doctest::Approx(std::sqrt(0.5)).epsilon(1e-9));
  CHECK(l[0].qw == doctest::Approx(std::sqrt(0.5)).epsilon(1e-9));
  CHECK(tum_yaw_rad(l[0]) == doctest::Approx(kPi / 2).epsilon(1e-8));
}

TEST_CASE("headings round-trip through the quaternion, unit norm, qw >= 0") {
  std::ostringstream s;
  TumWriter w(&s);
  const double headings[] = {0.0, 0.3, -0.3, 2.5, -2.5, 3.14159, -3.14159, kPi};
  uint64_t t = 0;
  for (double h : headings) w.pose(TumPose{t += 10000, 0.0, 0.0, h});
  const std::vector<TumLine> l = read_back(s.str());
  REQUIRE(l.size() == std::size(headings));
  for (size_t i = 0; i < l.size(); ++i) {
    CAPTURE(headings[i]);
    const double n2 = l[i].qx * l[i].qx + l[i].qy * l[i].qy + l[i].qz * l[i].qz + l[i].qw * l[i].qw;
    CHECK(n2 == doctest::Approx(1.0).epsilon(1e-8));
    CHECK(l[i].qw >= 0.0);
    const double d = std::remainder(tum_yaw_rad(l[i]) - headings[i], 2 * kPi);
    CHECK(std::fabs(d) < 1e-8);
  }
}

TEST_CASE("the time offset is added exactly: an epoch stamp keeps its microseconds") {
  // A data set's clock (MRCLAM: 1.25e9 s) would lose digits through a double of seconds.
  std::ostringstream s;
  TumWriter w(&s, 1248272272841000ULL);
  w.pose(TumPose{123457, 0.0, 0.0, 0.0});
  CHECK(s.str().rfind("1248272272.964457 ", 0) == 0);
}

TEST_CASE("write_tum_file: comments, one line per pose, unwritable path is an error") {
  const std::string path = "/tmp/poleslam_test_tum_" + std::to_string(::getpid()) + ".txt";
  std::string err;
  const std::vector<TumPose> poses = {{0, 0.0, 0.0, 0.0}, {500000, 1.0, 0.5, -1.0}};
  REQUIRE(write_tum_file(path, poses, 0, "unit test", &err));
  std::ifstream f(path);
  std::vector<TumLine> l;
  REQUIRE(read_tum(&f, path, &l, &err));
  REQUIRE(l.size() == 2);
  CHECK(l[1].t_s == doctest::Approx(0.5));
  CHECK(l[1].x == 1.0);
  CHECK(tum_yaw_rad(l[1]) == doctest::Approx(-1.0).epsilon(1e-8));
  std::remove(path.c_str());
  CHECK_FALSE(write_tum_file("/nonexistent_dir/x.tum", poses, 0, "", &err));
  CHECK(err.find("/nonexistent_dir/x.tum") != std::string::npos);
}

TEST_CASE("read_tum names the line of a malformed pose") {
  std::istringstream in("# header\n1 2 3 0 0 0 0 1\n1 2 3 0 0 0 1\n");
  std::vector<TumLine> l;
  std::string err;
  CHECK_FALSE(read_tum(&in, "traj.txt", &l, &err));
  CHECK(err.find("traj.txt:3") != std::string::npos);
  std::istringstream nan_in("1 nan 3 0 0 0 0 1\n");
  CHECK_FALSE(read_tum(&nan_in, "traj.txt", &l, &err));
  CHECK(err.find("traj.txt:1") != std::string::npos);
}
