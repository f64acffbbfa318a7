// Hardware-in-the-loop: `poleslam hil` runs the unmodified poleslamd as a separate process
// against the LIDAR and CAN emulators over loopback TCP and UDP, reads it over Modbus as a PLC
// and scores its TUM trajectory against the simulator's truth. Short runs (real time), 300
// particles, to stay light on shared CI cores.
#include <doctest/doctest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <string>

#include "integration/cli_run.hpp"

namespace {

struct Run {
  int exit_code = -1;
  std::string output;
  nlohmann::json j;
};

Run hil(const std::string& args) {
  const poleslam::test::Outcome o =
      poleslam::test::run_program(POLESLAM_CLI_PATH, "hil --daemon " + std::string(POLESLAMD_PATH) +
                                                         " --particles 300 --json " + args);
  Run r{o.exit_code, o.output,
        nlohmann::json::parse(poleslam::test::last_line(o.output), nullptr, false)};
  return r;
}

bool seen(const nlohmann::json& j, const char* bit) {
  const auto& b = j["modbus_status"]["bits_seen"];
  return std::find(b.begin(), b.end(), bit) != b.end();
}

uint64_t reads_with(const nlohmann::json& j, const char* bit) {
  const auto& r = j["modbus_status"]["reads_with_bit"];
  return r.contains(bit) ? r[bit].get<uint64_t>() : 0;
}

}  // namespace

TEST_CASE("hil without faults: the daemon tracks the truth and reports healthy devices") {
  const Run r = hil("--duration 10");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  REQUIRE(r.j.is_object());
  CHECK(r.j["daemon_exited_on_its_own"] == false);
  CHECK(r.j["daemon_clean_shutdown"] == true);
  CHECK(r.j["scored_poses"].get<int>() > 50);
  CHECK(r.j["pose_rmse_m"].get<double>() < 0.05);
  const auto& d = r.j["counters"]["daemon"];
  CHECK(d["lidar"]["scans_ok"].get<int>() > 50);
  CHECK(d["encoders"]["increments"].get<int>() > 300);
  CHECK(d["latency_us"]["count"].get<int>() > 50);
  CHECK(d["map"]["saves"].get<int>() >= 1);  // at shutdown
  CHECK(r.j["landmarks_found"].get<int>() > 3);
  CHECK(seen(r.j, "scanner_ok"));
  CHECK(seen(r.j, "encoders_ok"));
  CHECK(seen(r.j, "pose_valid"));
}

TEST_CASE("hil with a gyro on the CAN bus: the daemon turns by it, every step, no fault") {
  const Run r = hil("--duration 10 --world " + std::string(POLESLAM_GYRO_WORLD));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  REQUIRE(r.j.is_object());
  CHECK(r.j["pose_rmse_m"].get<double>() < 0.05);
  CHECK(r.j["counters"]["hil"]["gyro_frames_sent"].get<int>() > 300);
  const auto& d = r.j["counters"]["daemon"];
  REQUIRE(d.contains("gyro"));
  CHECK(d["gyro"]["samples"].get<int>() > 300);
  CHECK(d["gyro"]["samples"].get<int>() == d["filter"]["gyro_inputs"].get<int>());
  CHECK(d["gyro"]["missing"].get<int>() == 0);
  CHECK(d["gyro"]["out_of_order"].get<int>() == 0);
  CHECK(d["filter"]["rejected_gyro"].get<int>() == 0);
  CHECK(d["filter"]["gyro_fallback_steps"].get<int>() <= 2);  // before the first reading
  CHECK(d["filter"]["motion_steps"].get<int>() > 50);
  CHECK(seen(r.j, "encoders_ok"));
  // A healthy gyro keeps ENCODERS_OK set: at most the first reads lack it.
  const uint64_t r_reads = r.j["modbus_status"]["tallied"].get<uint64_t>();
  CHECK(r_reads - reads_with(r.j, "encoders_ok") <= 3);

  // The gyro silent for 3 s (longer than the 2 s stale timeout hil configures): the wheels' own
  // turn meanwhile, counted; the gyro's return too; the track holds.
  const Run s = hil("--duration 10 --world " + std::string(POLESLAM_GYRO_WORLD) +
                    " --faults gyro-silent@3:3");
  INFO(s.output);
  REQUIRE(s.exit_code == 0);
  const auto& ds = s.j["counters"]["daemon"];
  CHECK(s.j["counters"]["hil"]["gyro_silent_ticks"].get<int>() == 150);  // 3 s of 20 ms ticks
  CHECK(ds["gyro"]["stale_events"].get<int>() == 1);
  CHECK(ds["filter"]["gyro_gaps"].get<int>() == 1);
  // The steps of the 2.5 s after gyro_timeout_s (0.5 s): one per scan or odometry-only publish,
  // so between the scan rate's 25 and the encoder rate's 125 (wall-clock timing decides).
  CHECK(ds["filter"]["gyro_fallback_steps"].get<int>() >= 20);
  CHECK(ds["filter"]["gyro_fallback_steps"].get<int>() <= 140);
  CHECK(seen(s.j, "encoder_fault"));
  // ENCODERS_OK is clear while the gyro is stale (from 2 s into the silence to its return: about
  // 1 s, 10 reads at the PLC's 10 Hz), not only for the fault bit's hold after a transition.
  const uint64_t s_reads = s.j["modbus_status"]["tallied"].get<uint64_t>();
  CHECK(s_reads - reads_with(s.j, "encoders_ok") >= 5);
  CHECK(s.j["pose_rmse_m"].get<double>() < 0.05);
}

TEST_CASE("hil with the LIDAR unplugged for 2 s: counted, shown on Modbus, recovered") {
  const Run r = hil("--duration 12 --faults lidar-unplug@4:2");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  REQUIRE(r.j.is_object());
  CHECK(r.j["daemon_exited_on_its_own"] == false);
  CHECK(r.j["counters"]["hil"]["lidar_unplugs"] == 1);
  const auto& l = r.j["counters"]["daemon"]["lidar"];
  CHECK(l["disconnects"].get<int>() + l["watchdog_trips"].get<int>() >= 1);
  CHECK(l["reconnects"].get<int>() >= 1);
  CHECK(l["streaming"] == true);  // back after the cable returned
  CHECK(seen(r.j, "scanner_fault"));
  // scanner_ok was cleared while unplugged and set again after.
  CHECK(reads_with(r.j, "scanner_ok") < r.j["modbus_status"]["tallied"].get<uint64_t>());
  CHECK(reads_with(r.j, "scanner_ok") > 20);
  CHECK(r.j["pose_rmse_m"].get<double>() < 0.05);
}

TEST_CASE("hil with LIDAR bytes corrupted in bursts: every intact scan used, no reconnect") {
  // 5 % of the bytes in bursts of 64 on average: about a quarter of the telegrams come through
  // intact. The daemon must decode each of them and not reconnect a line that is only noisy.
  const Run r = hil("--duration 12 --faults lidar-corrupt-burst");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  REQUIRE(r.j.is_object());
  CHECK(r.j["daemon_exited_on_its_own"] == false);
  const auto& h = r.j["counters"]["hil"];
  const double fraction =
      h["lidar_bytes_corrupted"].get<double>() / std::max(1.0, h["lidar_bytes"].get<double>());
  CHECK(fraction > 0.03);
  CHECK(fraction < 0.08);
  CHECK(h["lidar_corruption_bursts"].get<int>() > 50);
  const int intact = h["lidar_scan_telegrams_intact"].get<int>();
  CHECK(intact > 10);
  CHECK(intact < h["lidar_scan_telegrams"].get<int>() / 2);
  const auto& l = r.j["counters"]["daemon"]["lidar"];
  // Every intact telegram decoded (one torn by the shutdown may be missing); a corrupted one
  // passes the 8-bit XOR one time in 256.
  CHECK(l["scans_ok"].get<int>() >= intact - 1);
  CHECK(l["scans_ok"].get<int>() <= intact + 3);
  CHECK(l["telegrams_rejected"].get<int>() > intact);
  CHECK(l["watchdog_trips"] == 0);
  CHECK(l["reconnects"] == 0);
  CHECK(seen(r.j, "scanner_fault"));
  CHECK(r.j["pose_rmse_m"].get<double>() < 0.05);
}

TEST_CASE("hil daemon-kill: the restarted daemon localises on the map saved before the kill") {
  // The map is saved every 5 s (map.save_period_s of the generated config); the kill at 7 s
  // finds one saved at about 5 s, and the new daemon tracks on it from the PLC's last pose.
  const Run r = hil("--duration 14 --faults daemon-kill@7");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  REQUIRE(r.j.is_object());
  CHECK(r.j["daemon_exited_on_its_own"] == false);
  CHECK(r.j["daemon_restarts"] == 1);
  const auto& s = r.j["restart"];
  REQUIRE(s.is_object());
  CHECK(s["mode"].get<std::string>().rfind("localise on the map", 0) == 0);
  CHECK(s["map_poles"].get<int>() > 3);
  CHECK(s["unscored_before_reseed"] == 0);  // no re-seed: it started from the PLC's pose
  CHECK(s["scored_poses"].get<int>() > 50);
  CHECK(s["pose_rmse_m"].get<double>() < 0.05);
  // The final health line is the restarted daemon's.
  const auto& f = r.j["counters"]["daemon"]["filter"];
  CHECK(f["mode"] == "localisation");
  CHECK(f["localisation"]["map_poles"].get<int>() == s["map_poles"].get<int>());
  CHECK(f["localisation"]["matched_observations"].get<int>() > 100);
}

TEST_CASE("hil: the PLC's \"localise on the saved map\" switches a mapping daemon") {
  const Run r = hil("--duration 12 --switch-to-localise-at 6");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  REQUIRE(r.j.is_object());
  const auto& s = r.j["switch"];
  CHECK(s["done"] == true);
  CHECK(s["save_result"] == 1);
  CHECK(s["result"] == 1);
  CHECK(s["scored_poses"].get<int>() > 50);
  CHECK(s["pose_rmse_m"].get<double>() < 0.05);
  const auto& f = r.j["counters"]["daemon"]["filter"];
  CHECK(f["mode"] == "localisation");
  CHECK(f["switches"] == 1);
  CHECK(f["localisation"]["matched_observations"].get<int>() > 100);
}
