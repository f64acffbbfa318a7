// Map files: exact round trip (more poles than a particle holds), every kind of damage detected
// with the line named, atomic replacement on disk.
#include <doctest/doctest.h>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

#include "estimator/particle_filter_cpu.hpp"
#include "fakes/synthetic_world.hpp"
#include "mapio/map_file.hpp"
#include "platform/atomic_file.hpp"

using namespace poleslam;
using mapio::PoleMap;

namespace {

PoleMap site_map(int poles) {
  PoleMap m;
  m.source = "slam";
  m.mode = "fastslam1";
  m.stamp_us = 123456789012ull;
  m.meta = {{"site", "hall B, east"}, {"robot", "mobidibot-3"}};
  m.pose = {true, 4.25, -3.0 / 7.0, 3.14159};
  for (int i = 0; i < poles; ++i) {
    mapio::MapPole p;
    p.id = i;
    p.x_m = 0.1 * i + 1.0 / 3.0;
    p.y_m = -17.25 + std::sin(i);
    p.cov_xx_m2 = 1e-4 * (1 + i % 5);
    p.cov_yy_m2 = 2e-4;
    p.cov_xy_m2 = -1e-5;
    p.seen_count = 3 + i;
    m.poles.push_back(p);
  }
  return m;
}

std::string encode(const PoleMap& m) {
  std::string text, err;
  REQUIRE_MESSAGE(mapio::encode_map(m, &text, &err), err);
  return text;
}

std::string decode_error(const std::string& text) {
  PoleMap m;
  std::string err;
  if (mapio::decode_map(text, "site.map", &m, &err)) return "";
  return err;
}

std::string temp_dir() {
  char tmpl[] = "/tmp/poleslam_mapio_XXXXXX";
  REQUIRE(mkdtemp(tmpl) != nullptr);
  return tmpl;
}

}  // namespace

TEST_CASE("a map of 100 poles round-trips exactly, pose and metadata included") {
  const PoleMap m = site_map(100);
  const std::string text = encode(m);
  PoleMap back;
  std::string err;
  REQUIRE_MESSAGE(mapio::decode_map(text, "site.map", &back, &err), err);
  REQUIRE(back.poles.size() == 100);
  for (size_t i = 0; i < m.poles.size(); ++i) {
    CHECK(back.poles[i].id == m.poles[i].id);
    CHECK(back.poles[i].x_m == m.poles[i].x_m);  // bit for bit, not approximately
    CHECK(back.poles[i].y_m == m.poles[i].y_m);
    CHECK(back.poles[i].cov_xx_m2 == m.poles[i].cov_xx_m2);
    CHECK(back.poles[i].cov_xy_m2 == m.poles[i].cov_xy_m2);
    CHECK(back.poles[i].cov_yy_m2 == m.poles[i].cov_yy_m2);
    CHECK(back.poles[i].seen_count == m.poles[i].seen_count);
  }
  CHECK(back.pose.valid);
  CHECK(back.pose.y_m == m.pose.y_m);
  CHECK(back.pose.theta_rad == m.pose.theta_rad);
  CHECK(back.stamp_us == m.stamp_us);
  CHECK(back.source == "slam");
  CHECK(back.mode == "fastslam1");
  CHECK(back.meta == m.meta);
  CHECK(encode(back) == text);  // and the text is stable
}

TEST_CASE("the map of an estimate: confirmed landmarks, unique ids, the pose") {
  estimator::Estimate e;
  e.stamp_us = 42;
  e.pose = {1.0f, 2.0f, -0.5f};
  e.landmark_count = 2;
  e.map[0] = {3.0f, 4.0f, 0.01f, 0.0f, 0.02f, 7, -1};
  e.map[1] = {5.0f, 6.0f, 0.0f, 0.0f, 0.0f, 9, 17};
  PoleMap m = mapio::map_from_estimate(e, "slam", "thesis");
  REQUIRE(m.poles.size() == 2);
  CHECK(m.poles[0].id == 0);  // not every pole has a known id: indices (ids must be unique)
  CHECK(m.poles[1].id == 1);
  e.map[0].id = 4;
  m = mapio::map_from_estimate(e, "slam", "thesis");
  CHECK(m.poles[0].id == 4);  // every pole has a distinct known id: kept
  CHECK(m.poles[1].id == 17);
  e.map[0].id = 17;
  m = mapio::map_from_estimate(e, "slam", "thesis");
  CHECK(m.poles[0].id == 0);  // the same known id twice: indices again
  CHECK(m.poles[1].id == 1);
  CHECK(m.poles[0].cov_yy_m2 == doctest::Approx(0.02));
  CHECK(m.pose.valid);
  CHECK(m.pose.theta_rad == -0.5);
  CHECK(m.mode == "thesis");
}

TEST_CASE("the map of a running filter is its site map, and it round-trips") {
  // GIVEN a CPU filter that drove a lap of the synthetic world (7 poles)
  const test::SyntheticWorld world;
  estimator::FilterConfig cfg;
  cfg.particles = 200;
  cfg.geometry.wheel_radius_m = static_cast<float>(world.wheel_radius_m);
  cfg.geometry.track_width_m = static_cast<float>(world.track_m);
  estimator::ParticleFilterCpu f;
  REQUIRE(f.init(cfg) == estimator::Status::kOk);
  for (const test::SyntheticStep& s : world.generate(500, 3)) {
    REQUIRE(f.predict(s.wheels) == estimator::Status::kOk);
    REQUIRE(f.update(s.scan) == estimator::Status::kOk);
  }
  // WHEN its map is taken for saving
  const PoleMap m = mapio::map_from_filter(f, "slam");
  // THEN it holds the site map's poles (or the best particle's while that is empty)
  const int32_t expect =
      f.site_map().count() > 0 ? f.site_map().count() : f.estimate().landmark_count;
  CHECK(static_cast<int32_t>(m.poles.size()) == expect);
  CHECK(expect >= 5);
  CHECK(m.mode == "fastslam1");
  CHECK(m.pose.x_m == f.estimate().pose.x_m);
  PoleMap back;
  std::string err;
  REQUIRE_MESSAGE(mapio::decode_map(encode(m), "f.map", &back, &err), err);
  CHECK(back.poles.size() == m.poles.size());
}

TEST_CASE("every single-byte change of a map is detected") {
  const std::string text = encode(site_map(12));
  int detected = 0, changes = 0;
  for (size_t i = 0; i < text.size(); ++i) {
    for (char c : {'0', '7', ',', '\n', 'x'}) {
      if (text[i] == c) continue;
      std::string bad = text;
      bad[i] = c;
      ++changes;
      if (!decode_error(bad).empty()) ++detected;
    }
  }
  CHECK(detected == changes);
}

TEST_CASE("a cut, a lost line, an older or newer version, CRLF, trailing bytes: clear errors") {
  const std::string text = encode(site_map(5));
  for (size_t cut = 0; cut < text.size(); ++cut) {
    INFO("cut at " << cut);
    CHECK(!decode_error(text.substr(0, cut)).empty());
  }
  CHECK(decode_error(text.substr(0, text.size() - 1)).find("cut short") != std::string::npos);
  const size_t end_line = text.rfind("end,");
  CHECK(decode_error(text.substr(0, end_line)).find("no end line") != std::string::npos);

  // A pole line removed (and the CRC recomputed by hand would still not match the count).
  const size_t p = text.find("pole,2,");
  std::string lost = text;
  lost.erase(p, text.find('\n', p) - p + 1);
  CHECK(decode_error(lost).find("5 poles announced, 4 read") != std::string::npos);

  std::string v2 = text;
  v2.replace(0, v2.find('\n'), "poleslam-map,2");
  CHECK(decode_error(v2).find("site.map:1: map format version 2 is not supported") !=
        std::string::npos);
  CHECK(decode_error("x,y\n").find("not a PoleSLAM map") != std::string::npos);
  CHECK(decode_error("").find("empty") != std::string::npos);
  CHECK(decode_error(text + "pole,9,0,0,0,0,0,1\n").find("after the end line") !=
        std::string::npos);

  std::string crlf;
  for (char c : text) {
    if (c == '\n') crlf += '\r';
    crlf += c;
  }
  CHECK(!decode_error(crlf).empty());

  std::string flipped = text;
  const size_t digit = flipped.find("pole,3,") + 8;
  flipped[digit] = flipped[digit] == '1' ? '2' : '1';
  CHECK(decode_error(flipped).find("checksum mismatch") != std::string::npos);
}

TEST_CASE("values a map cannot hold are refused when writing and when reading") {
  PoleMap m = site_map(2);
  std::string text, err;
  m.poles[1].x_m = NAN;
  CHECK_FALSE(mapio::encode_map(m, &text, &err));
  CHECK(err.find("pole 1") != std::string::npos);
  m = site_map(2);
  m.poles[0].cov_xy_m2 = 1.0;  // |xy| > sqrt(xx yy): not a covariance
  CHECK_FALSE(mapio::encode_map(m, &text, &err));
  m = site_map(2);
  m.source = "a,b";
  CHECK_FALSE(mapio::encode_map(m, &text, &err));

  // Hand-edited lines with a valid checksum still have their values checked.
  const auto with_crc = [](std::string body, int poles) {
    char end[64];
    std::snprintf(end, sizeof end, "end,%d,crc32=%08x\n", poles,
                  mapio::map_crc32(body.data(), body.size()));
    return body + end;
  };
  const std::string head = "poleslam-map,1\n";
  CHECK(decode_error(with_crc(head + "pole,1,inf,0,0,0,0,1\n", 1)).find("site.map:2: pole") !=
        std::string::npos);
  CHECK(decode_error(with_crc(head + "pole,1,0,0,0,0,0,-4\n", 1)).find("seen_count") !=
        std::string::npos);
  CHECK(decode_error(with_crc(head + "pole,1,0,0,0,0,0,1\npole,1,2,2,0,0,0,1\n", 2))
            .find("site.map:3: pole: id 1 given twice") != std::string::npos);
  CHECK(decode_error(with_crc(head + "pole,1,0,0\n", 1)).find("expected 8 fields") !=
        std::string::npos);
  CHECK(decode_error(with_crc(head + "colour,red\n", 0)).find("unknown record 'colour'") !=
        std::string::npos);
  CHECK(decode_error(with_crc(head + "# a site survey\npole,-1,0,0,0,0,0,0\n", 1)).empty());
}

TEST_CASE("map files are replaced atomically; errors name the file") {
  const std::string dir = temp_dir();
  const std::string path = dir + "/site.map";
  std::string err;
  REQUIRE_MESSAGE(mapio::save_map_file(path, site_map(30), &err), err);
  REQUIRE_MESSAGE(mapio::save_map_file(path, site_map(40), &err), err);
  PoleMap back;
  REQUIRE_MESSAGE(mapio::load_map_file(path, &back, &err) == mapio::LoadStatus::kOk, err);
  CHECK(back.poles.size() == 40);
  CHECK(access((path + ".tmp").c_str(), F_OK) != 0);  // no temporary file left behind

  CHECK_FALSE(mapio::save_map_file(dir + "/no/such/folder/site.map", site_map(1), &err));
  CHECK(err.find("no/such/folder/site.map") != std::string::npos);
  CHECK(err.find("open") != std::string::npos);
  CHECK(mapio::load_map_file(dir + "/missing.map", &back, &err) == mapio::LoadStatus::kMissing);
  CHECK(err.find("missing.map': no such file") != std::string::npos);

  // A damaged file on disk is refused by load and stays as it was.
  {
    FILE* f = std::fopen(path.c_str(), "r+b");
    REQUIRE(f != nullptr);
    std::fseek(f, 40, SEEK_SET);
    std::fputc('9', f);
    std::fclose(f);
  }
  CHECK(mapio::load_map_file(path, &back, &err) == mapio::LoadStatus::kCorrupt);
  CHECK(err.find(path) != std::string::npos);
  std::remove(path.c_str());
  rmdir(dir.c_str());
}
