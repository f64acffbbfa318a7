// platform/cli/cmd_modbus_serve.cpp: `poleslam modbus-serve` serves the pose register map
// (docs/modbus.md) fed by the simulated robot, so a PLC / LabVIEW client can be developed with
// no robot at hand.
//
// The loop plays the estimator thread of the robot: at --rate-hz it advances the simulator to
// the wall clock (times --speed), runs the pose source on every tick, publishes a PoseSnapshot
// (wait-free) and runs the commands the clients wrote. The Modbus server runs on its own thread.
// Pose sources: "filter" (the particle filter, --backend cpu or cuda, on the simulated encoders and
// scans, default), "odometry" (wheel dead reckoning) and "truth" (the simulator's ground truth).
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <signal.h>
#include <time.h>

#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>
#include <utility>

#include "backend_factory.hpp"
#include "command.hpp"
#include "estimator/config.hpp"
#include "estimator/reflector_extraction.hpp"
#include "estimator/types.hpp"
#include "hal/scan_frame.hpp"
#include "report.hpp"
#include "modbus_server/pose_server.hpp"
#include "pipeline/sim_setup.hpp"
#include "pipeline/slam_runner.hpp"
#include "sim/simulator.hpp"
#include "units/angle.hpp"

namespace poleslam::cli {
namespace {

namespace pm = poleslam::platform::modbus;
namespace est = poleslam::estimator;

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) {
  g_stop.store(true);
}

uint64_t mono_us() {
  timespec ts{};
  if (clock_gettime(CLOCK_MONOTONIC, &ts) != 0) return 0;
  return static_cast<uint64_t>(ts.tv_sec) * 1000000u + static_cast<uint64_t>(ts.tv_nsec) / 1000u;
}

using units::wrap_angle;

enum class Source { kFilter, kOdometry, kTruth };

// The simulated robot and whichever pose source drives the published pose.
class SimRobot {
 public:
  SimRobot(const sim::WorldConfig& world, uint64_t seed, Source source, int particles,
           std::string backend)
      : world_(world),
        seed_(seed),
        source_(source),
        particles_(particles),
        backend_(std::move(backend)),
        sim_(new sim::Simulator(world, seed)) {}

  /// Allocates the filter (source kFilter). @return false with *error.
  bool init(std::string* error) {
    start_pose_.x_m = static_cast<float>(world_.path.empty() ? 0.0 : world_.path[0].x_m);
    start_pose_.y_m = static_cast<float>(world_.path.empty() ? 0.0 : world_.path[0].y_m);
    start_pose_.theta_rad = static_cast<float>(world_.start_theta_rad);
    reset_odometry(start_pose_);
    if (source_ != Source::kFilter) return true;
    est::FilterConfig fc = pipeline::filter_config_for_world(world_);
    fc.particles = particles_;
    fc.seed = seed_;
    fc.initial_pose = start_pose_;
    reflector_ = pipeline::reflector_config_for_world(world_);
    const char* why = nullptr;
    if (est::validate(fc, &why) != est::Status::kOk) {
      *error = std::string("filter configuration: ") + (why != nullptr ? why : "invalid");
      return false;
    }
    std::string unavailable;
    filter_ = bench::make_filter(backend_, &unavailable);
    if (!filter_) {
      *error = unavailable;
      return false;
    }
    const est::Status st = filter_->init(fc);
    if (st != est::Status::kOk) {
      *error = std::string("filter init: ") + est::to_string(st);
      return false;
    }
    return true;
  }

  /// Advances one control period (restarting the drive when the path is done).
  /// @return false only when the world cannot be simulated at all.
  bool step() {
    sim::SimTick t;
    if (!sim_->next(&t)) {
      // Path complete: drive it again. A closed path ends where it starts, so the pose
      // source keeps running; an open one restarts from the start pose.
      stamp_offset_us_ = last_stamp_us_;
      sim_.reset(new sim::Simulator(world_, seed_ + (++restarts_)));
      if (!sim_->next(&t)) return false;
      if (!world_.closed) reset_source(start_pose_);
    }
    last_stamp_us_ = stamp_offset_us_ + t.stamp_us;
    truth_ = t;
    const double r = world_.robot.wheel_radius_m;
    const double dl = r * t.left_increment_rad, dr = r * t.right_increment_rad;
    const double ds = 0.5 * (dl + dr), dth = (dr - dl) / world_.robot.track_width_m;
    odo_x_ += ds * std::cos(odo_theta_ + 0.5 * dth);
    odo_y_ += ds * std::sin(odo_theta_ + 0.5 * dth);
    odo_theta_ = wrap_angle(odo_theta_ + dth);
    if (filter_) {
      est::WheelInput in;
      in.stamp_us = last_stamp_us_;
      in.left_rad = static_cast<float>(t.left_increment_rad);
      in.right_rad = static_cast<float>(t.right_increment_rad);
      filter_ok_ = filter_->predict(in) == est::Status::kOk;
      if (t.has_scan) update_with_scan(sim_->scan());
    }
    return true;
  }

  void reset_source(const est::Pose2& pose) {
    reset_odometry(pose);
    if (filter_) filter_ok_ = filter_->reset(pose) == est::Status::kOk;
  }
  const est::Pose2& start_pose() const { return start_pose_; }
  uint64_t stamp_us() const { return last_stamp_us_; }
  bool has_filter() const { return filter_ != nullptr; }
  const est::Estimate* estimate() const { return filter_ ? &filter_->estimate() : nullptr; }
  uint64_t restarts() const { return restarts_; }

  pm::PoseSnapshot snapshot() const {
    pm::PoseSnapshot s;
    s.stamp_us = last_stamp_us_;
    s.status_bits = pm::status_bits::kEncodersOk | pm::status_bits::kScannerOk |
                    pm::status_bits::kSimulated | pm::status_bits::kPoseValid;
    if (source_ == Source::kFilter) {
      const est::Estimate& e = filter_->estimate();
      s.x_m = e.pose.x_m;
      s.y_m = e.pose.y_m;
      s.theta_rad = e.pose.theta_rad;
      s.var_x_m2 = e.cov[0][0];
      s.var_y_m2 = e.cov[1][1];
      s.var_theta_rad2 = e.cov[2][2];
      s.neff = e.neff;
      s.landmark_count = static_cast<uint32_t>(e.landmark_count < 0 ? 0 : e.landmark_count);
      s.mode = pm::FilterMode::kSlam;
      if (filter_ok_) s.status_bits |= pm::status_bits::kFilterOk;
      const double ratio = filter_->config().fastslam.resample_neff_ratio;
      if (e.neff < ratio * filter_->config().particles) s.status_bits |= pm::status_bits::kNeffLow;
      if (e.landmark_count >= est::kMaxLandmarks) s.status_bits |= pm::status_bits::kMapFull;
    } else if (source_ == Source::kOdometry) {
      s.x_m = odo_x_;
      s.y_m = odo_y_;
      s.theta_rad = odo_theta_;
      s.mode = pm::FilterMode::kDeadReckoning;
    } else {
      s.x_m = truth_.truth_x_m;
      s.y_m = truth_.truth_y_m;
      s.theta_rad = truth_.truth_theta_rad;
      s.mode = pm::FilterMode::kDeadReckoning;
    }
    return s;
  }

 private:
  void reset_odometry(const est::Pose2& p) {
    odo_x_ = p.x_m;
    odo_y_ = p.y_m;
    odo_theta_ = p.theta_rad;
  }

  void update_with_scan(const hal::ScanFrame& f) {
    const est::RawScanView view = pipeline::view_of(f, last_stamp_us_, reflective_, valid_);
    est::ReflectorStats rs;
    const est::Status xs = est::extract_reflectors(view, reflector_, &scan_, &rs);
    if (xs != est::Status::kOk && xs != est::Status::kCapacity) return;
    scan_.stamp_us = last_stamp_us_;
    filter_ok_ = filter_->update(scan_) == est::Status::kOk;
  }

  sim::WorldConfig world_;
  uint64_t seed_;
  Source source_;
  int particles_;
  std::string backend_;
  std::unique_ptr<sim::Simulator> sim_;
  std::unique_ptr<est::Filter> filter_;
  est::ReflectorConfig reflector_;
  est::Scan scan_{};
  uint8_t reflective_[hal::ScanFrame::kMaxBeams] = {};
  uint8_t valid_[hal::ScanFrame::kMaxBeams] = {};
  est::Pose2 start_pose_;
  sim::SimTick truth_;
  double odo_x_ = 0.0, odo_y_ = 0.0, odo_theta_ = 0.0;
  bool filter_ok_ = true;
  uint64_t stamp_offset_us_ = 0, last_stamp_us_ = 0, restarts_ = 0;
};

bool save_map(const est::Estimate& e, const std::string& path, std::string* error) {
  nlohmann::json j;
  j["stamp_us"] = e.stamp_us;
  j["pose"] = {{"x_m", e.pose.x_m}, {"y_m", e.pose.y_m}, {"theta_rad", e.pose.theta_rad}};
  nlohmann::json lms = nlohmann::json::array();
  for (int32_t i = 0; i < e.landmark_count && i < est::kMaxLandmarks; ++i) {
    const est::MapLandmark& m = e.map[i];
    lms.push_back({{"x_m", m.x_m},
                   {"y_m", m.y_m},
                   {"cov_xx", m.cov_xx},
                   {"cov_xy", m.cov_xy},
                   {"cov_yy", m.cov_yy},
                   {"seen_count", m.seen_count},
                   {"id", m.id}});
  }
  j["landmarks"] = lms;
  std::ofstream out(path);
  if (!out) {
    *error = "cannot open '" + path + "' for writing";
    return false;
  }
  out << j.dump(2) << "\n";
  out.flush();
  if (!out) {
    *error = "cannot write '" + path + "'";
    return false;
  }
  return true;
}

int run_modbus_serve(int argc, char** argv) {
  CLI::App app{
      "Serve the Modbus TCP pose register map (docs/modbus.md) fed by the simulated "
      "robot."};
  int port = 1502;
  std::string bind = "127.0.0.1";
  std::string world_file;
  uint64_t seed = 1;
  double duration_s = 0.0;
  double rate_hz = 100.0;
  double speed = 1.0;
  std::string word_order_text = "ABCD";
  std::string source_text = "filter";
  std::string backend = "cpu";
  int particles = 300;
  int max_clients = 64;
  std::string map_file;
  bool json = false;
  bool quiet = false;
  app.add_option("--port", port, "TCP port (0 = any free port, printed)")
      ->check(CLI::Range(0, 65535));
  app.add_option("--bind", bind, "IPv4 address to listen on (0.0.0.0 for a PLC on the network)");
  app.add_option("--world", world_file, "world YAML file (default: the built-in lab hall)");
  app.add_option("--seed", seed, "simulator and filter seed");
  app.add_option("--duration", duration_s,
                 "stop after S seconds of wall time (0 = run until "
                 "SIGINT/SIGTERM)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--rate-hz", rate_hz, "publish rate")->check(CLI::Range(1.0, 1000.0));
  app.add_option("--speed", speed, "simulated seconds per wall second")
      ->check(CLI::Range(0.1, 50.0));
  app.add_option("--word-order", word_order_text, "32-bit word order: ABCD, CDAB, BADC, DCBA");
  app.add_option("--source", source_text, "published pose: filter, odometry or truth");
  app.add_option("--particles", particles, "filter particles")->check(CLI::Range(1, 100000));
  app.add_option("--backend", backend, "filter backend (source filter): cpu | cuda")
      ->check(CLI::IsMember({"cpu", "cuda"}));
  app.add_option("--max-clients", max_clients, "simultaneous Modbus clients")
      ->check(CLI::Range(1, 1000));
  app.add_option("--map-file", map_file, "where the save-map command writes the map (JSON)");
  app.add_flag("--json", json, "print a JSON summary as the last line");
  app.add_flag("--quiet", quiet, "no status line every second");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return parse_exit(app, e);
  }

  pm::ServerConfig cfg;
  cfg.bind_address = bind;
  cfg.port = static_cast<uint16_t>(port);
  cfg.max_clients = max_clients;
  if (!pm::parse_word_order(word_order_text.c_str(), &cfg.word_order)) {
    std::fprintf(stderr,
                 "poleslam modbus-serve: --word-order '%s': expected ABCD, CDAB, BADC "
                 "or DCBA\n",
                 word_order_text.c_str());
    return 2;
  }
  Source source = Source::kFilter;
  if (source_text == "odometry") {
    source = Source::kOdometry;
  } else if (source_text == "truth") {
    source = Source::kTruth;
  } else if (source_text != "filter") {
    std::fprintf(stderr,
                 "poleslam modbus-serve: --source '%s': expected filter, odometry or "
                 "truth\n",
                 source_text.c_str());
    return 2;
  }

  sim::WorldConfig world = sim::default_world();
  std::string error;
  if (!world_file.empty() && !sim::load_world(world_file, &world, &error)) {
    std::fprintf(stderr, "poleslam modbus-serve: %s\n", error.c_str());
    return 1;
  }
  if (!sim::validate_world(world, &error)) {
    std::fprintf(stderr, "poleslam modbus-serve: world '%s': %s\n",
                 world_file.empty() ? "built-in" : world_file.c_str(), error.c_str());
    return 1;
  }

  SimRobot robot(world, seed, source, particles, backend);
  if (!robot.init(&error)) {
    std::fprintf(stderr, "poleslam modbus-serve: %s\n", error.c_str());
    return 1;
  }

  pm::PoseServer server;
  if (server.start(cfg, &error) != hal::Status::kOk) {
    std::fprintf(stderr, "poleslam modbus-serve: %s\n", error.c_str());
    return 1;
  }
  std::printf("modbus-serve: listening on %s:%u (word order %s), source %s, world %s\n",
              bind.c_str(), server.port(), pm::to_string(cfg.word_order), source_text.c_str(),
              world.name.empty() ? "built-in" : world.name.c_str());
  std::printf("  check: mbpoll -m tcp -p %u -0 -r 0 -c 1 -t 3:float%s -1 %s   (expect 123456)\n",
              server.port(), cfg.word_order == pm::WordOrder::kABCD ? " -B" : "",
              bind == "0.0.0.0" ? "127.0.0.1" : bind.c_str());
  std::fflush(stdout);

  g_stop.store(false);
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  struct sigaction old_int {
  }, old_term{};
  if (sigaction(SIGINT, &sa, &old_int) != 0 || sigaction(SIGTERM, &sa, &old_term) != 0) {
    std::fprintf(stderr, "poleslam modbus-serve: sigaction failed\n");
    server.stop();
    return 1;
  }

  const double control_period_s = world.robot.control_period_s;
  const int64_t period_ns = static_cast<int64_t>(1e9 / rate_hz);
  const uint64_t t0 = mono_us();
  uint64_t ticks = 0, published = 0, commands_run = 0, overruns = 0;
  uint16_t cmd_done_seq = 0;
  pm::CommandResult cmd_result = pm::CommandResult::kNone;
  bool map_saved = false;
  uint64_t next_status_us = t0 + 1000000u;
  timespec deadline{};
  clock_gettime(CLOCK_MONOTONIC, &deadline);
  int rc = 0;
  while (!g_stop.load()) {
    const uint64_t now = mono_us();
    const double elapsed_s = static_cast<double>(now - t0) * 1e-6;
    if (duration_s > 0.0 && elapsed_s >= duration_s) break;
    // Catch the simulation up with the wall clock (bounded, so a slow filter cannot spiral).
    const uint64_t due = static_cast<uint64_t>(elapsed_s * speed / control_period_s);
    int steps = 0;
    while (ticks < due && steps < 50) {
      if (!robot.step()) {
        std::fprintf(stderr, "poleslam modbus-serve: the simulator stopped (invalid world)\n");
        rc = 1;
        g_stop.store(true);
        break;
      }
      ++ticks;
      ++steps;
    }
    if (ticks < due) {
      ++overruns;
      ticks = due;  // drop the backlog rather than fall ever further behind
    }

    pm::Command cmd;
    while (server.poll_command(&cmd)) {
      ++commands_run;
      cmd_done_seq = cmd.seq;
      switch (cmd.code) {
        case pm::CommandCode::kResetFilter:
          robot.reset_source(robot.start_pose());
          cmd_result = pm::CommandResult::kOk;
          break;
        case pm::CommandCode::kResetAtPose: {
          est::Pose2 p;
          p.x_m = cmd.reset_x_m;
          p.y_m = cmd.reset_y_m;
          p.theta_rad = static_cast<float>(wrap_angle(cmd.reset_theta_rad));
          const bool finite =
              std::isfinite(p.x_m) && std::isfinite(p.y_m) && std::isfinite(cmd.reset_theta_rad);
          if (finite) robot.reset_source(p);
          cmd_result = finite ? pm::CommandResult::kOk : pm::CommandResult::kFailed;
          break;
        }
        case pm::CommandCode::kSaveMap: {
          if (!robot.has_filter() || map_file.empty()) {
            cmd_result = pm::CommandResult::kUnsupported;
            break;
          }
          std::string why;
          const bool ok = save_map(*robot.estimate(), map_file, &why);
          if (!ok) std::fprintf(stderr, "poleslam modbus-serve: save map: %s\n", why.c_str());
          map_saved = map_saved || ok;
          cmd_result = ok ? pm::CommandResult::kOk : pm::CommandResult::kFailed;
          break;
        }
        case pm::CommandCode::kLocaliseOnSavedMap:
          // The filter has no fixed-map localisation mode yet (estimator::Filter).
          cmd_result = pm::CommandResult::kUnsupported;
          break;
        case pm::CommandCode::kNone:
          break;
      }
      if (!quiet) {
        std::printf("modbus-serve: command %u %s -> %u\n", cmd.seq, pm::to_string(cmd.code),
                    static_cast<unsigned>(cmd_result));
      }
    }

    pm::PoseSnapshot snap = robot.snapshot();
    snap.cmd_done_seq = cmd_done_seq;
    snap.cmd_result = cmd_result;
    if (map_saved) snap.status_bits |= pm::status_bits::kMapSaved;
    server.publish(snap);
    ++published;

    if (!quiet && now >= next_status_us) {
      next_status_us += 1000000u;
      const pm::ServerStats st = server.stats();
      std::printf("t=%7.1fs pose (%8.3f, %8.3f, %6.3f) lm %u clients %llu requests %llu\n",
                  elapsed_s, snap.x_m, snap.y_m, snap.theta_rad, snap.landmark_count,
                  static_cast<unsigned long long>(st.clients_connected),
                  static_cast<unsigned long long>(st.requests));
      std::fflush(stdout);
    }

    deadline.tv_nsec += static_cast<long>(period_ns);
    while (deadline.tv_nsec >= 1000000000L) {
      deadline.tv_nsec -= 1000000000L;
      ++deadline.tv_sec;
    }
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &deadline, nullptr) == EINTR) {
      if (g_stop.load()) break;
    }
  }
  const pm::ServerStats st = server.stats();
  const uint16_t served_port = server.port();
  server.stop();
  sigaction(SIGINT, &old_int, nullptr);
  sigaction(SIGTERM, &old_term, nullptr);

  const pm::PoseSnapshot last = robot.snapshot();
  std::printf(
      "modbus-serve: %llu publishes, %llu sim ticks (%llu laps restarted, %llu overruns), "
      "%llu connections, %llu requests, %llu exceptions, %llu commands\n",
      static_cast<unsigned long long>(published), static_cast<unsigned long long>(ticks),
      static_cast<unsigned long long>(robot.restarts()), static_cast<unsigned long long>(overruns),
      static_cast<unsigned long long>(st.connections_accepted),
      static_cast<unsigned long long>(st.requests), static_cast<unsigned long long>(st.exceptions),
      static_cast<unsigned long long>(commands_run));
  if (json) {
    nlohmann::json j;
    j["port"] = served_port;
    j["source"] = source_text;
    j["word_order"] = pm::to_string(cfg.word_order);
    j["publishes"] = published;
    j["sim_ticks"] = ticks;
    j["overruns"] = overruns;
    j["connections"] = st.connections_accepted;
    j["requests"] = st.requests;
    j["exceptions"] = st.exceptions;
    j["commands"] = commands_run;
    j["clients_dropped"] =
        st.dropped_bad_header + st.dropped_mid_request + st.dropped_timeout + st.dropped_io_error;
    j["pose"] = {{"x_m", last.x_m}, {"y_m", last.y_m}, {"theta_rad", last.theta_rad}};
    j["landmarks"] = last.landmark_count;
    std::printf("%s\n", j.dump().c_str());
  }
  return rc;
}

CommandRegistrar reg("modbus-serve", "serve the Modbus TCP pose registers from the simulator",
                     &run_modbus_serve);

}  // namespace
}  // namespace poleslam::cli
