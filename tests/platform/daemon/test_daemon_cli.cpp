// build/bin/poleslamd as systemd would start it: a configuration error exits 2 with the key
// named, before any device is opened; --check accepts a valid file.
#include <doctest/doctest.h>

#include <unistd.h>

#include <fstream>
#include <string>

#include "integration/cli_run.hpp"

namespace {

poleslam::test::Outcome run_daemon(const std::string& args) {
  return poleslam::test::run_program(POLESLAMD_PATH, args);
}

std::string config_file(const std::string& name, const std::string& text) {
  const std::string path = "/tmp/poleslamd_test_" + std::to_string(::getpid()) + "_" + name;
  std::ofstream(path) << text;
  return path;
}

// A scanner at a serial device that does not exist: a config error must stop the daemon before
// it would try (and retry) the device.
const char* kDevices =
    "lidar: {protocol: lms2xx, device: /dev/poleslam-no-such-tty}\n"
    "encoders: {transport: udp, bind_port: 0, peer_port: 9}\n"
    "modbus: {enabled: false}\n";

}  // namespace

TEST_CASE("poleslamd: an unknown key exits 2 naming the key") {
  const poleslam::test::Outcome o = run_daemon(
      "--config " + config_file("unknown.yaml", std::string(kDevices) + "filter: {sigma: 1}\n"));
  CHECK(o.exit_code == 2);
  CHECK(o.output.find("sigma") != std::string::npos);
  CHECK(o.output.find("unknown.yaml:4:") != std::string::npos);
  CHECK(o.output.find("lidar:") == std::string::npos);  // no device was touched
}

TEST_CASE("poleslamd: a bad value exits 2 naming the key") {
  const poleslam::test::Outcome o = run_daemon(
      "--config " + config_file("bad.yaml", std::string(kDevices) + "runtime: {motion: fast}\n"));
  CHECK(o.exit_code == 2);
  CHECK(o.output.find("runtime.motion: 'fast' is not one of") != std::string::npos);
}

TEST_CASE("poleslamd: a missing device key exits 2 naming it") {
  const poleslam::test::Outcome o =
      run_daemon("--config " + config_file("missing.yaml",
                                           "lidar: {protocol: lms2xx}\nencoders: {transport: "
                                           "socketcan}\n"));
  CHECK(o.exit_code == 2);
  CHECK(o.output.find("lidar.device: missing") != std::string::npos);
}

TEST_CASE("poleslamd: a missing file, no --config and a localise start without its map exit 2") {
  CHECK(run_daemon("--config /nonexistent/poleslamd.yaml").exit_code == 2);
  CHECK(run_daemon("").exit_code == 2);
  poleslam::test::Outcome o = run_daemon(
      "--config " + config_file("loc.yaml", std::string(kDevices) + "start: {mode: localise}\n"));
  CHECK(o.exit_code == 2);
  CHECK(o.output.find("start.map_file: missing") != std::string::npos);
  o = run_daemon("--check --config " +
                 config_file("loc2.yaml", std::string(kDevices) +
                                              "start: {mode: localise, map_file: "
                                              "/nonexistent/site.map}\n"));
  CHECK(o.exit_code == 2);
  CHECK(o.output.find("start.map_file") != std::string::npos);
}

TEST_CASE("poleslamd --check accepts a valid file without opening anything") {
  const poleslam::test::Outcome o =
      run_daemon("--check --config " + config_file("ok.yaml", kDevices));
  CHECK(o.exit_code == 0);
  CHECK(o.output.find("configuration ok") != std::string::npos);
}
