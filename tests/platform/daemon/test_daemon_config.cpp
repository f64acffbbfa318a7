// poleslamd's configuration reader: every error names file:line:column and the dotted key, and
// nothing is half-applied.
#include <doctest/doctest.h>

#include <stdlib.h>

#include <fstream>
#include <sstream>
#include <string>

#include "daemon/config.hpp"
#include "mapio/map_file.hpp"

using poleslam::daemon::DaemonConfig;
using poleslam::daemon::parse_config;

namespace {

const char* kBase =
    "lidar: {protocol: cola-b, host: 10.0.0.2, port: 2112, rssi_reflective_threshold: 200}\n"
    "encoders:\n"
    "  transport: socketcan\n"
    "  interface: can1\n"
    "  left: {node_id: 3, counts_per_rev: 2048, gear_ratio: 12.5, direction: 1}\n"
    "  right: {node_id: 4, counts_per_rev: 2048, gear_ratio: 12.5, direction: -1}\n";

std::string error_of(const std::string& text) {
  DaemonConfig c;
  std::string err;
  CHECK_FALSE(parse_config(text, "robot.yaml", &c, &err));
  return err;
}

}  // namespace

TEST_CASE("a minimal configuration reads with its values and the defaults") {
  DaemonConfig c;
  std::string err;
  REQUIRE_MESSAGE(parse_config(std::string(kBase) + "robot: {mount_x_m: 0.3, track_width_m: 0.6}\n"
                                                    "filter: {particles: 200}\n",
                               "robot.yaml", &c, &err),
                  err);
  CHECK(c.lidar.protocol == poleslam::daemon::LidarProtocol::kColaB);
  CHECK(c.lidar.host == "10.0.0.2");
  CHECK(c.lidar.rssi_reflective_threshold == 200);
  CHECK(c.encoders.interface == "can1");
  CHECK(c.encoders.adapter.decoder.left.node_id == 3);
  CHECK(c.encoders.adapter.decoder.right.direction == -1);
  CHECK(c.encoders.adapter.decoder.left.gear_ratio == doctest::Approx(12.5));
  CHECK(c.filter.sensor.mount_x_m == doctest::Approx(0.3f));
  CHECK(c.filter.geometry.track_width_m == doctest::Approx(0.6f));
  CHECK(c.filter.particles == 200);
  CHECK(c.backend == "cpu");
  CHECK(c.modbus.enabled);
}

TEST_CASE("extraction: the standout settings read, default on, and are range-checked") {
  DaemonConfig c;
  std::string err;
  REQUIRE_MESSAGE(parse_config(kBase, "robot.yaml", &c, &err), err);
  CHECK(c.extraction.standout_search_beams == 2);
  CHECK(c.extraction.min_standout_m == 0.0f);
  REQUIRE_MESSAGE(parse_config(std::string(kBase) +
                                   "extraction: {min_standout_m: 0.02, standout_search_beams: 0}\n",
                               "robot.yaml", &c, &err),
                  err);
  CHECK(c.extraction.min_standout_m == doctest::Approx(0.02f));
  CHECK(c.extraction.standout_search_beams == 0);
  CHECK(error_of(std::string(kBase) + "extraction: {min_standout_m: 5}\n")
            .find("extraction.min_standout_m") != std::string::npos);
  CHECK(error_of(std::string(kBase) + "extraction: {standout_search_beams: -1}\n")
            .find("extraction.standout_search_beams") != std::string::npos);
}

TEST_CASE("the installed example configuration is valid") {
  DaemonConfig c;
  std::string err;
  CHECK_MESSAGE(poleslam::daemon::load_config(POLESLAM_EXAMPLE_CONFIG, &c, &err), err);
}

TEST_CASE("an unknown key is an error naming the key and where it is") {
  const std::string e = error_of(std::string(kBase) + "modbus: {prot: 502}\n");
  CHECK(e.find("robot.yaml:7:") == 0);
  CHECK(e.find("modbus.prot: unknown key") != std::string::npos);
  CHECK(error_of(std::string(kBase) + "lidarr: {}\n").find("lidarr: unknown key") !=
        std::string::npos);
  CHECK(error_of(std::string(kBase) + "filter: {partikles: 3}\n").find("partikles") !=
        std::string::npos);
}

TEST_CASE("a bad value is an error naming the key and the value") {
  CHECK(error_of(std::string(kBase) + "modbus: {port: 70000}\n")
            .find("modbus.port: expected an "
                  "integer in [0, 65535], got "
                  "'70000'") != std::string::npos);
  CHECK(error_of(std::string(kBase) + "backend: gpu\n").find("backend: 'gpu' is not one of") !=
        std::string::npos);
  CHECK(error_of(std::string(kBase) + "runtime: {odometry_only_after_s: .nan}\n")
            .find("runtime.odometry_only_after_s") != std::string::npos);
  CHECK(error_of(std::string(kBase) + "robot: {track_width_m: -1}\n").find("track_width_m") !=
        std::string::npos);
  CHECK(error_of(std::string(kBase) + "modbus: {word_order: XYZW}\n").find("modbus.word_order") !=
        std::string::npos);
}

TEST_CASE("gyro: the section's values, its errors, and gyro_turn only with a gyro") {
  CHECK(error_of(std::string(kBase) + "filter: {gyro_turn: true}\n")
            .find("filter.gyro_turn: needs a gyro: section") != std::string::npos);
  DaemonConfig c;
  std::string err;
  REQUIRE_MESSAGE(parse_config(std::string(kBase) +
                                   "gyro: {cob_id: 0x186, rate_bits: 32, rate_lsb_radps: 1e-6, "
                                   "direction: -1, sequence_byte: 4, expected_period_s: 0.01, "
                                   "stale_timeout_s: 0.2, max_rate_radps: 5, node_id: 6, "
                                   "heartbeat_timeout_s: 0.5, latency_s: 0.012}\n"
                                   "filter: {gyro_turn: true}\n",
                               "robot.yaml", &c, &err),
                  err);
  CHECK(c.gyro.enabled);
  CHECK(c.filter.geometry.gyro_turn);
  CHECK(c.gyro.decoder.cob_id == 0x186);
  CHECK(c.gyro.decoder.rate_bits == 32);
  CHECK(c.gyro.decoder.rate_lsb_radps == 1e-6);
  CHECK(c.gyro.decoder.direction == -1);
  CHECK(c.gyro.decoder.sequence_byte == 4);
  CHECK(c.gyro.decoder.expected_period_us == 10000);
  CHECK(c.gyro.decoder.stale_timeout_us == 200000);
  CHECK(c.gyro.decoder.max_rate_radps == 5.0);
  CHECK(c.gyro.decoder.node_id == 6);
  CHECK(c.gyro.decoder.heartbeat_timeout_us == 500000);
  CHECK(c.gyro.decoder.latency_us == 12000);
  DaemonConfig none;
  REQUIRE(parse_config(kBase, "robot.yaml", &none, &err));
  CHECK_FALSE(none.gyro.enabled);
  // The bus is shared: the drives' ids (left node 3) are not the gyro's.
  CHECK(error_of(std::string(kBase) + "gyro: {cob_id: 0x183}\n").find("gyro.cob_id") !=
        std::string::npos);
  CHECK(error_of(std::string(kBase) + "gyro: {cob_id: 0x80}\n").find("gyro.cob_id") !=
        std::string::npos);
  CHECK(error_of(std::string(kBase) + "gyro: {node_id: 4}\n").find("gyro.node_id") !=
        std::string::npos);
  CHECK(error_of(std::string(kBase) + "gyro: {rate_bits: 24}\n").find("gyro.rate_bits") !=
        std::string::npos);
  CHECK(error_of(std::string(kBase) + "gyro: {direction: 0}\n").find("gyro.direction") !=
        std::string::npos);
  CHECK(
      error_of(std::string(kBase) + "gyro: {rate_lsb_radps: .nan}\n").find("gyro.rate_lsb_radps") !=
      std::string::npos);
  CHECK(error_of(std::string(kBase) + "gyro: {rate_offset: 7}\n").find("gyro") !=
        std::string::npos);  // 16 bits from byte 7 do not fit in 8 bytes
  CHECK(error_of(std::string(kBase) + "gyro: {cob_idd: 1}\n").find("gyro.cob_idd") !=
        std::string::npos);
  // A drive's heartbeat id (node 4: 0x704) is named in hexadecimal.
  CHECK(error_of(std::string(kBase) + "gyro: {cob_id: 0x704}\n").find("heartbeat (0x704)") !=
        std::string::npos);
  // A bare `gyro:` is an error, not a silent "no gyro"; `gyro: {}` is a gyro with defaults.
  CHECK(error_of(std::string(kBase) + "gyro:\n").find("empty section") != std::string::npos);
  DaemonConfig defaults;
  REQUIRE_MESSAGE(parse_config(std::string(kBase) + "gyro: {}\n", "robot.yaml", &defaults, &err),
                  err);
  CHECK(defaults.gyro.enabled);
  // The runtime refuses rates above 100 rad/s, so the decoder's bound may not exceed it; a stale
  // timeout that would round to 0 (off) is refused, 0 itself is allowed.
  CHECK(
      error_of(std::string(kBase) + "gyro: {max_rate_radps: 200}\n").find("gyro.max_rate_radps") !=
      std::string::npos);
  CHECK(error_of(std::string(kBase) + "gyro: {stale_timeout_s: 1e-7}\n")
            .find("gyro.stale_timeout_s") != std::string::npos);
  DaemonConfig off;
  REQUIRE_MESSAGE(
      parse_config(std::string(kBase) + "gyro: {stale_timeout_s: 0}\n", "robot.yaml", &off, &err),
      err);
  CHECK(off.gyro.decoder.stale_timeout_us == 0);
  CHECK(off.gyro.decoder.latency_us == 0);  // the default: stamped when received
  // A latency above 0.5 s (or below 0) names the key and its range.
  CHECK(error_of(std::string(kBase) + "gyro: {latency_s: 0.6}\n").find("gyro.latency_s") !=
        std::string::npos);
  CHECK(error_of(std::string(kBase) + "gyro: {latency_s: -0.01}\n").find("gyro.latency_s") !=
        std::string::npos);
}

TEST_CASE(
    "the LIDAR's noisy-line watchdog: default 5 s, follows a longer watchdog, never shorter") {
  const std::string lidar =
      "lidar: {protocol: cola-b, host: h, port: 2112, "
      "rssi_reflective_threshold: 1";
  const std::string enc = std::string(kBase).substr(std::string(kBase).find("encoders:"));
  DaemonConfig c;
  std::string err;
  REQUIRE_MESSAGE(parse_config(kBase, "robot.yaml", &c, &err), err);
  CHECK(c.lidar.timing.noisy_watchdog_us == 5000000u);
  REQUIRE_MESSAGE(parse_config(lidar + ", watchdog_s: 8}\n" + enc, "robot.yaml", &c, &err), err);
  CHECK(c.lidar.timing.noisy_watchdog_us == 8000000u);
  REQUIRE_MESSAGE(parse_config(lidar + ", noisy_watchdog_s: 2.5}\n" + enc, "robot.yaml", &c, &err),
                  err);
  CHECK(c.lidar.timing.noisy_watchdog_us == 2500000u);
  CHECK(error_of(lidar + ", watchdog_s: 1, noisy_watchdog_s: 0.5}\n" + enc)
            .find("lidar.noisy_watchdog_s: must be >= lidar.watchdog_s") != std::string::npos);
}

TEST_CASE("a device the protocol needs but the file lacks is an error naming the key") {
  CHECK(error_of("lidar: {protocol: lms2xx}\n").find("lidar.device: missing") != std::string::npos);
  CHECK(error_of("lidar: {protocol: cola-a, port: 2111, rssi_reflective_threshold: 1}\n")
            .find("lidar.host: missing") != std::string::npos);
  CHECK(error_of("lidar: {protocol: cola-b, host: h, rssi_reflective_threshold: 1}\n")
            .find("encoders: missing section") != std::string::npos);
  CHECK(error_of("lidar: {protocol: cola-b, host: h, rssi_reflective_threshold: 1}\n"
                 "encoders: {transport: udp}\n")
            .find("encoders.peer_port: missing") != std::string::npos);
  CHECK(error_of("encoders: {transport: udp}\n").find("lidar: missing section") !=
        std::string::npos);
}

TEST_CASE("the same node id for both drives is refused") {
  const std::string e = error_of(
      "lidar: {protocol: cola-b, host: h, rssi_reflective_threshold: 1}\n"
      "encoders: {transport: socketcan, left: {node_id: 5}, right: {node_id: 5}}\n");
  CHECK(e.find("encoders.right.node_id") != std::string::npos);
}

namespace {

/// A saved map of `n` poles in a fresh temporary folder; returns its path.
std::string write_map(int n) {
  char tmpl[] = "/tmp/poleslam_daemon_cfg_XXXXXX";
  REQUIRE(mkdtemp(tmpl) != nullptr);
  poleslam::mapio::PoleMap m;
  m.source = "slam";
  for (int i = 0; i < n; ++i) {
    poleslam::mapio::MapPole p;
    p.id = i;
    p.x_m = 1.5 * i;
    p.y_m = 2.0 - 0.5 * i;
    p.cov_xx_m2 = p.cov_yy_m2 = 1e-4;
    p.seen_count = 3;
    m.poles.push_back(p);
  }
  const std::string path = std::string(tmpl) + "/site.map";
  std::string err;
  REQUIRE(poleslam::mapio::save_map_file(path, m, &err));
  return path;
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream t;
  t << in.rdbuf();
  return t.str();
}

}  // namespace

TEST_CASE("start.mode localise reads and checks the saved map") {
  const std::string map = write_map(5);
  DaemonConfig c;
  std::string err;
  REQUIRE_MESSAGE(parse_config(std::string(kBase) + "start: {mode: localise, map_file: " + map +
                                   ", global: true}\n",
                               "robot.yaml", &c, &err),
                  err);
  CHECK(c.start.localise);
  CHECK(c.start.global);
  CHECK(c.start.map_file == map);
  REQUIRE(c.start.map.poles.size() == 5);
  CHECK(c.start.map.poles[4].x_m == doctest::Approx(6.0));
  // Tracking is the default.
  DaemonConfig t;
  REQUIRE(parse_config(std::string(kBase) + "start: {mode: localise, map_file: " + map + "}\n",
                       "robot.yaml", &t, &err));
  CHECK_FALSE(t.start.global);
  // SLAM stays the default and takes no map.
  DaemonConfig d;
  REQUIRE(parse_config(std::string(kBase) + "start: {mode: slam}\n", "robot.yaml", &d, &err));
  CHECK_FALSE(d.start.localise);
  std::string e = error_of(std::string(kBase) + "start: {mode: slam, map_file: " + map + "}\n");
  CHECK(e.find("start.map_file") != std::string::npos);
}

TEST_CASE("start.mode localise: a missing, absent, damaged or empty map names start.map_file") {
  std::string e = error_of(std::string(kBase) + "start: {mode: localise}\n");
  CHECK(e.find("start.map_file: missing") != std::string::npos);
  e = error_of(std::string(kBase) + "start: {mode: localise, map_file: /nonexistent/site.map}\n");
  CHECK(e.find("start.map_file") != std::string::npos);
  CHECK(e.find("/nonexistent/site.map") != std::string::npos);
  // One changed digit: the CRC no longer matches.
  const std::string map = write_map(3);
  std::string text = slurp(map);
  const size_t at = text.find("1.5");
  REQUIRE(at != std::string::npos);
  text[at] = '2';
  {
    std::ofstream out(map, std::ios::binary | std::ios::trunc);
    out << text;
  }
  e = error_of(std::string(kBase) + "start: {mode: localise, map_file: " + map + "}\n");
  CHECK(e.find("start.map_file") != std::string::npos);
  CHECK(e.find("checksum mismatch") != std::string::npos);
  const std::string empty = write_map(0);
  e = error_of(std::string(kBase) + "start: {mode: localise, map_file: " + empty + "}\n");
  CHECK(e.find("no poles") != std::string::npos);
  e = error_of(std::string(kBase) + "map: {save_period_s: 5}\n");
  CHECK(e.find("map.save_period_s") != std::string::npos);
}
