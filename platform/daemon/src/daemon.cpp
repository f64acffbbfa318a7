// The daemon's loop (daemon.hpp, docs/daemon.md).
#include "daemon/daemon.hpp"

#include <nlohmann/json.hpp>

#include <sched.h>
#include <time.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>

#include "backend_factory.hpp"
#include "can_encoder/can_wheel_encoder.hpp"
#include "can_gyro/can_gyro.hpp"
#include "estimator/localizer.hpp"
#include "logio/tum.hpp"
#include "mapio/map_file.hpp"
#include "modbus_server/pose_server.hpp"
#include "platform/posix_clock.hpp"
#include "platform/serial_stream.hpp"
#include "platform/socketcan_bus.hpp"
#include "platform/tcp_stream.hpp"
#include "platform/udp_can_bus.hpp"
#include "runtime/runtime.hpp"
#include "sick_lidar/scanner.hpp"
#include "units/angle.hpp"

namespace poleslam::daemon {

namespace est = poleslam::estimator;
namespace pm = poleslam::platform::modbus;
namespace ce = poleslam::drivers::can_encoder;
namespace cg = poleslam::drivers::can_gyro;
namespace sick = poleslam::drivers::sick;
using nlohmann::json;

void LatencyHistogram::add(uint64_t us) {
  const uint64_t bin = us / kBinUs;
  ++bins_[bin < kBins ? bin : kBins];
  ++count_;
  if (us > max_us_) max_us_ = us;
}

uint64_t LatencyHistogram::quantile_us(double q) const {
  if (count_ == 0) return 0;
  const auto target = static_cast<uint64_t>(std::ceil(q * static_cast<double>(count_)));
  uint64_t seen = 0;
  for (uint32_t i = 0; i <= kBins; ++i) {
    seen += bins_[i];
    if (seen >= target && seen > 0) return i < kBins ? (i + 1) * uint64_t{kBinUs} : max_us_;
  }
  return max_us_;
}

namespace {

constexpr uint32_t kCanReopenUs = 1000000;       // a bus that failed is reopened this often
constexpr uint32_t kScanPollUs = 2000;           // longest wait in one loop turn
constexpr uint64_t kHeartbeatPublishUs = 50000;  // publish at least this often (status word)
constexpr size_t kWheelRing = 256;

void log_line(const char* level, const std::string& text) {
  std::fprintf(stderr, "poleslamd: %s: %s\n", level, text.c_str());
  std::fflush(stderr);
}

uint64_t encoder_faults(const ce::EncoderStats& s, const hal::CanBusStats& b) {
  uint64_t n = s.sync_missed + s.sync_duplicates + s.sync_out_of_order + s.sync_malformed +
               s.incomplete_epochs + s.stamp_not_advanced + s.resyncs + s.bus_errors + b.rx_errors +
               b.rx_overruns + b.bus_off_events;
  for (const ce::WheelStats& w : s.wheel) {
    n += w.duplicates + w.missing + w.out_of_order + w.jumps + w.malformed + w.stale_events +
         w.dead_events + w.boot_ups + w.untrusted;
  }
  return n;
}

uint64_t gyro_faults(const cg::GyroStats& s) {
  return s.malformed + s.duplicates + s.out_of_order + s.same_stamp + s.missing + s.implausible +
         s.saturated + s.stale_events + s.dead_events + s.boot_ups + s.untrusted;
}

uint64_t scanner_faults(const sick::SickDriverStats& s) {
  return s.base.scans_dropped + s.base.telegrams_rejected + s.base.bytes_discarded +
         s.base.reconnects + s.base.watchdog_trips + s.disconnects + s.reconnect_failures +
         s.reply_timeouts + s.naks + s.decode_errors;
}

/// A localiser on `map`: tracking from `pose` (spread by initial_sigma_*), or global. The map was
/// checked by mapio; the localiser's own checks (float range, covariances) are the last word.
std::unique_ptr<est::Localizer> make_localiser(const std::string& backend, est::FilterConfig fc,
                                               const mapio::PoleMap& map, bool global,
                                               const est::Pose2& pose, std::string* error) {
  fc.localisation.global_start = global;
  fc.initial_pose = pose;
  return bench::start_localizer(backend, fc, mapio::site_landmarks(map), error);
}

json wheel_json(const ce::WheelStats& w) {
  return {{"tpdo_frames", w.tpdo_frames},
          {"samples_used", w.samples_used},
          {"duplicates", w.duplicates},
          {"missing", w.missing},
          {"out_of_order", w.out_of_order},
          {"jumps", w.jumps},
          {"wraps", w.wraps},
          {"malformed", w.malformed},
          {"stale_events", w.stale_events},
          {"dead_events", w.dead_events},
          {"boot_ups", w.boot_ups},
          {"heartbeats", w.heartbeats},
          {"untrusted", w.untrusted}};
}

}  // namespace

struct Daemon::Impl : runtime::Sink {
  explicit Impl(const DaemonConfig& c) : cfg(c) {}

  DaemonConfig cfg;
  platform::PosixClock clock;
  std::unique_ptr<est::Filter> filter;
  est::Localizer* localiser = nullptr;  // `filter` when localising on a saved map, else null
  std::unique_ptr<runtime::Runtime> rt;
  pm::PoseServer server;
  bool modbus_up = false;

  // Scanner.
  std::unique_ptr<hal::ByteStream> stream;
  std::unique_ptr<sick::SickScannerBase> scanner;
  hal::ScanFrame frame;
  uint64_t last_scan_us = 0;
  uint64_t scanner_open_failures = 0;

  // Encoders.
  platform::SocketCanBus socketcan;
  platform::UdpCanBus udpcan;
  hal::CanBus* bus = nullptr;
  std::unique_ptr<ce::CanWheelEncoder> encoder;
  bool bus_open = false;
  uint64_t bus_retry_at_us = 0;
  uint64_t bus_open_failures = 0, bus_failures = 0;
  hal::WheelIncrement ring[kWheelRing];
  size_t ring_head = 0, ring_len = 0;
  uint64_t wheel_ring_overflows = 0;
  // Gyro (optional): its decoder sees every frame the encoder adapter receives, through the tap;
  // its readings wait here, like the increments, until the scan they precede is stepped.
  std::unique_ptr<cg::GyroDecoder> gyro;
  std::unique_ptr<cg::GyroTapBus> gyro_tap;
  hal::YawRateSample gyro_ring[kWheelRing];
  size_t gyro_head = 0, gyro_len = 0;
  uint64_t gyro_ring_overflows = 0;
  uint64_t last_increment_us = 0;  // stamp of the newest increment received
  uint64_t scans_held = 0, odometry_gaps = 0;
  bool in_gap = false;

  // Publishing.
  std::ofstream tum_file;
  std::unique_ptr<logio::TumWriter> tum;
  uint64_t tum_poses = 0;
  LatencyHistogram latency;
  uint64_t pending_scan_rx_us = 0;  // the scan being stepped (0: none)
  bool filter_ok = true;
  uint64_t last_publish_us = 0;
  uint64_t publishes = 0;
  uint16_t cmd_done_seq = 0;
  pm::CommandResult cmd_result = pm::CommandResult::kNone;
  uint64_t commands = 0;
  bool map_saved = false;
  uint64_t map_saves = 0, map_save_failures = 0;
  uint64_t filter_switches = 0;  // Modbus "localise on the saved map" commands carried out
  // Fault bits: the counter sums at the last change and when they changed.
  uint64_t enc_fault_sum = 0, scan_fault_sum = 0;
  uint64_t enc_fault_at_us = 0, scan_fault_at_us = 0;
  bool enc_fault_seen = false, scan_fault_seen = false;

  uint64_t start_us = 0;
  uint64_t max_turn_us = 0;  // longest loop turn (a stalled process shows here)

  bool init(std::string* error) {
    std::string why;
    if (cfg.start.localise) {
      auto loc = make_localiser(cfg.backend, cfg.filter, cfg.start.map, cfg.start.global,
                                cfg.filter.initial_pose, &why);
      if (!loc) {
        *error = "start.map_file: " + cfg.start.map_file + ": " + why;
        return false;
      }
      localiser = loc.get();
      filter = std::move(loc);
      log_line("info", std::string("localising on ") + cfg.start.map_file + " (" +
                           std::to_string(cfg.start.map.poles.size()) + " poles, " +
                           (cfg.start.global ? "global start" : "tracking from the start pose") +
                           ")");
    } else {
      filter = bench::make_filter(cfg.backend, &why);
      if (!filter) {
        *error = "backend: " + why;
        return false;
      }
      const est::Status st = filter->init(cfg.filter);
      if (st != est::Status::kOk) {
        *error = std::string("filter init: ") + est::to_string(st);
        return false;
      }
    }
    rt = std::make_unique<runtime::Runtime>(filter.get(), cfg.runtime, this);
    if (!cfg.trajectory.empty()) {
      tum_file.open(cfg.trajectory, std::ios::out | std::ios::trunc);
      if (!tum_file) {
        *error =
            "logging.trajectory: cannot open '" + cfg.trajectory + "': " + std::strerror(errno);
        return false;
      }
      tum = std::make_unique<logio::TumWriter>(&tum_file);
      tum->comment("poleslamd trajectory; t = CLOCK_MONOTONIC seconds");
    }
    if (cfg.modbus.enabled) {
      if (server.start(cfg.modbus.server, &why) != hal::Status::kOk) {
        *error = "modbus: " + why;
        return false;
      }
      modbus_up = true;
    }
    // Scanner transport and adapter (opened lazily by the adapter's reconnect).
    if (cfg.lidar.protocol == LidarProtocol::kLms2xx) {
      auto s = std::make_unique<platform::SerialStream>(cfg.lidar.device, cfg.lidar.baud);
      if (s->open() != hal::Status::kOk) {
        ++scanner_open_failures;
        log_line("warning", "lidar: cannot open " + cfg.lidar.device + " (" +
                                std::strerror(s->last_errno()) + "); retrying");
      }
      sick::Lms2xxScannerConfig lc;
      lc.timing = cfg.lidar.timing;
      lc.initial_baud = cfg.lidar.baud;
      lc.target_baud = cfg.lidar.target_baud;
      scanner = std::make_unique<sick::Lms2xxScanner>(*s, clock, lc);
      stream = std::move(s);
    } else {
      auto s = std::make_unique<platform::TcpStream>(cfg.lidar.host, cfg.lidar.port, 200000);
      if (s->connect() != hal::Status::kOk) {
        ++scanner_open_failures;
        log_line("warning", "lidar: cannot connect to " + cfg.lidar.host + ":" +
                                std::to_string(cfg.lidar.port) + "; retrying");
      }
      sick::ColaScannerConfig cc;
      cc.variant = cfg.lidar.protocol == LidarProtocol::kColaA ? sick::ColaVariant::kA
                                                               : sick::ColaVariant::kB;
      cc.timing = cfg.lidar.timing;
      cc.login = cfg.lidar.login;
      cc.decode.rssi_reflective_threshold = cfg.lidar.rssi_reflective_threshold;
      scanner = std::make_unique<sick::ColaScanner>(*s, clock, cc);
      stream = std::move(s);
    }
    bus = cfg.encoders.transport == CanTransport::kUdp ? static_cast<hal::CanBus*>(&udpcan)
                                                       : static_cast<hal::CanBus*>(&socketcan);
    hal::CanBus* encoder_bus = bus;
    if (cfg.gyro.enabled) {
      gyro = std::make_unique<cg::GyroDecoder>(cfg.gyro.decoder);
      gyro_tap = std::make_unique<cg::GyroTapBus>(*bus, *gyro);
      encoder_bus = gyro_tap.get();
    }
    encoder = std::make_unique<ce::CanWheelEncoder>(*encoder_bus, clock, cfg.encoders.adapter);
    const char* ewhy = nullptr;
    if (encoder->init(&ewhy) != hal::Status::kOk) {
      *error = std::string("encoders: ") + (ewhy != nullptr ? ewhy : "invalid");
      return false;
    }
    return true;
  }

  void open_bus(uint64_t now) {
    if (bus_open || now < bus_retry_at_us) return;
    hal::Status st;
    std::string what;
    if (cfg.encoders.transport == CanTransport::kUdp) {
      platform::UdpCanConfig u;
      u.bind_address = cfg.encoders.bind_address;
      u.bind_port = cfg.encoders.bind_port;
      u.peer_address = cfg.encoders.peer_address;
      u.peer_port = cfg.encoders.peer_port;
      st = udpcan.open(u);
      what = "udp " + u.bind_address + ":" + std::to_string(u.bind_port);
    } else {
      platform::SocketCanConfig sc;
      sc.interface = cfg.encoders.interface;
      st = socketcan.open(sc);
      what = "socketcan " + sc.interface;
    }
    if (st == hal::Status::kOk) {
      bus_open = true;
      log_line("info", "encoders: " + what + " open");
      return;
    }
    if (bus_open_failures++ == 0) {
      log_line("warning", "encoders: cannot open " + what + " (" + hal::to_string(st) +
                              "); retrying every second");
    }
    bus_retry_at_us = now + kCanReopenUs;
  }

  void close_bus(uint64_t now, hal::Status why) {
    ++bus_failures;
    log_line("warning",
             std::string("encoders: bus failed (") + hal::to_string(why) + "); reopening");
    if (cfg.encoders.transport == CanTransport::kUdp) {
      udpcan.close();
    } else {
      socketcan.close();
    }
    bus_open = false;
    bus_retry_at_us = now + kCanReopenUs;
  }

  /// Moves the gyro readings the tap has decoded into the gyro ring.
  void drain_gyro() {
    if (!gyro_tap) return;
    hal::YawRateSample g;
    while (gyro_tap->pop(&g) == hal::Status::kOk) {
      if (gyro_len == kWheelRing) {
        apply_wheels(UINT64_MAX);  // as for the increments: counted, never silent
        ++gyro_ring_overflows;
      }
      gyro_ring[(gyro_head + gyro_len) % kWheelRing] = g;
      ++gyro_len;
    }
  }

  /// Reads wheel increments (and gyro readings) into the rings, waiting at most wait_us for the
  /// first increment.
  void read_encoders(uint64_t now, uint32_t wait_us) {
    if (!bus_open) {
      // Nothing arrives while the bus is closed: the gyro goes stale by the clock as it would
      // with the bus open (else its health would read true through the whole outage).
      if (gyro) (void)gyro->check(clock.now_us());
      return;
    }
    struct Drain {
      Impl* m;
      ~Drain() {
        m->drain_gyro();
        if (m->gyro) (void)m->gyro->check(m->clock.now_us());  // a silent gyro goes stale
      }
    } drain{this};
    for (int i = 0; i < 64; ++i) {
      hal::WheelIncrement inc;
      const hal::Status st = encoder->poll(&inc, i == 0 ? wait_us : 0);
      drain_gyro();
      if (st == hal::Status::kOk) {
        if (ring_len == kWheelRing) {
          // Cannot happen with a loop that keeps up; counted rather than silently lost.
          apply_wheels(UINT64_MAX);
          ++wheel_ring_overflows;
        }
        ring[(ring_head + ring_len) % kWheelRing] = inc;
        if (inc.stamp_us > last_increment_us) last_increment_us = inc.stamp_us;
        ++ring_len;
        continue;
      }
      if (st == hal::Status::kTimeout || st == hal::Status::kStale ||
          st == hal::Status::kWouldBlock) {
        return;
      }
      close_bus(now, st);
      return;
    }
  }

  /// Hands the runtime every buffered increment and gyro reading stamped at or before
  /// `until_us`, in stamp order (a gyro reading first on a tie: it holds from its stamp on).
  void apply_wheels(uint64_t until_us) {
    for (;;) {
      const bool w_ok = ring_len > 0 && ring[ring_head].stamp_us <= until_us;
      const bool g_ok = gyro_len > 0 && gyro_ring[gyro_head].stamp_us <= until_us;
      if (!w_ok && !g_ok) return;
      if (g_ok && (!w_ok || gyro_ring[gyro_head].stamp_us <= ring[ring_head].stamp_us)) {
        const hal::YawRateSample& g = gyro_ring[gyro_head];
        rt->on_gyro(g.stamp_us, g.rate_radps);
        gyro_head = (gyro_head + 1) % kWheelRing;
        --gyro_len;
        continue;
      }
      const hal::WheelIncrement& w = ring[ring_head];
      rt->on_wheels(w.stamp_us, w.left_rad, w.right_rad);
      ring_head = (ring_head + 1) % kWheelRing;
      --ring_len;
    }
  }

  void on_published(const runtime::Published& p) override {
    filter_ok = p.filter_ok;
    publish_snapshot();
    const uint64_t done = clock.now_us();
    if (p.kind == runtime::StepKind::kScan && pending_scan_rx_us != 0) {
      latency.add(done > pending_scan_rx_us ? done - pending_scan_rx_us : 0);
    }
    if (tum) {
      const est::Estimate& e = *p.estimate;
      logio::TumPose tp{p.stamp_us, e.pose.x_m, e.pose.y_m, e.pose.theta_rad};
      tum->pose(tp);
      tum_file.flush();  // a killed daemon leaves every published pose on disk
      ++tum_poses;
    }
  }

  /// True while the newest wheel increment is older than runtime.max_odometry_gap_s at `t`.
  bool gap_at(uint64_t t) const {
    const uint64_t max = cfg.max_odometry_gap_us;
    return max > 0 &&
           (last_increment_us == 0 || (t > last_increment_us && t - last_increment_us > max));
  }
  /// gap_at() for a scan, counting each gap once (when the first scan is held).
  bool odometry_gap(uint64_t t) {
    const bool gap = gap_at(t);
    if (gap && !in_gap && last_increment_us != 0) ++odometry_gaps;
    in_gap = gap;
    return gap;
  }

  void update_faults(uint64_t now) {
    const uint64_t e =
        encoder_faults(encoder->stats(), bus_open ? bus->stats() : hal::CanBusStats{}) +
        bus_open_failures + bus_failures + wheel_ring_overflows + odometry_gaps +
        (gyro ? gyro_faults(gyro->stats()) + gyro_tap->overflows() + gyro_ring_overflows +
                    rt->stats().gyro_fallback_steps
              : 0);
    if (e != enc_fault_sum) {
      enc_fault_sum = e;
      enc_fault_at_us = now;
      enc_fault_seen = true;
    }
    const uint64_t s =
        scanner_faults(scanner->detail()) + scanner_open_failures + rt->stats().rejected_raw_scans;
    if (s != scan_fault_sum) {
      scan_fault_sum = s;
      scan_fault_at_us = now;
      scan_fault_seen = true;
    }
  }

  void publish_snapshot() {
    const uint64_t now = clock.now_us();
    update_faults(now);
    const est::Estimate& e = filter->estimate();
    pm::PoseSnapshot s;
    s.stamp_us = e.stamp_us;
    s.x_m = e.pose.x_m;
    s.y_m = e.pose.y_m;
    s.theta_rad = units::wrap_angle(static_cast<double>(e.pose.theta_rad));
    s.var_x_m2 = e.cov[0][0];
    s.var_y_m2 = e.cov[1][1];
    s.var_theta_rad2 = e.cov[2][2];
    s.neff = e.neff;
    s.landmark_count = static_cast<uint32_t>(e.landmark_count < 0 ? 0 : e.landmark_count);
    s.mode = localiser != nullptr ? pm::FilterMode::kLocalisation : pm::FilterMode::kSlam;
    const bool finite = std::isfinite(s.x_m) && std::isfinite(s.y_m) && std::isfinite(s.theta_rad);
    if (filter_ok && finite)
      s.status_bits |= pm::status_bits::kPoseValid | pm::status_bits::kFilterOk;
    if (e.neff < filter->config().fastslam.resample_neff_ratio * filter->config().particles) {
      s.status_bits |= pm::status_bits::kNeffLow;
    }
    if (e.landmark_count >= est::kMaxLandmarks) s.status_bits |= pm::status_bits::kMapFull;
    // A configured gyro is part of the odometry: while it is stale, dead or not yet heard the
    // encoders are not OK (a transition alone would show only for fault_hold_s).
    if (bus_open && encoder->decoder().healthy() && !gap_at(now) && (!gyro || gyro->healthy())) {
      s.status_bits |= pm::status_bits::kEncodersOk;
    }
    const bool scan_fresh = last_scan_us != 0 && now - last_scan_us < cfg.lidar.timing.watchdog_us;
    if (scanner->streaming() && scan_fresh) s.status_bits |= pm::status_bits::kScannerOk;
    const auto hold = static_cast<uint64_t>(cfg.fault_hold_s * 1e6);
    if (enc_fault_seen && now - enc_fault_at_us <= hold)
      s.status_bits |= pm::status_bits::kEncoderFault;
    if (scan_fault_seen && now - scan_fault_at_us <= hold)
      s.status_bits |= pm::status_bits::kScannerFault;
    if (map_saved) s.status_bits |= pm::status_bits::kMapSaved;
    if (rt->track().degraded) s.status_bits |= pm::status_bits::kTrackDegraded;
    s.cmd_done_seq = cmd_done_seq;
    s.cmd_result = cmd_result;
    if (modbus_up) server.publish(s);
    last_publish_us = now;
    ++publishes;
  }

  bool save_map(const char* why) {
    if (cfg.map_file.empty()) return false;
    std::string err;
    const mapio::PoleMap m =
        mapio::map_from_filter(*filter, localiser != nullptr ? "localisation" : "slam");
    if (!mapio::save_map_file(cfg.map_file, m, &err)) {
      ++map_save_failures;
      log_line("error", std::string("map save (") + why + "): " + err);
      return false;
    }
    ++map_saves;
    map_saved = true;
    log_line("info", std::string("map saved (") + why + "): " + cfg.map_file + ", " +
                         std::to_string(m.poles.size()) + " poles");
    return true;
  }

  /// The Modbus "localise on the saved map" command: the map last saved to map.file replaces the
  /// running filter with a localiser tracking from the current pose (the saved map and the pose
  /// are in the same frame when this daemon saved it). The runtime applies the old filter's
  /// pending motion first; the localiser weighs on the configured backend. Unsupported without
  /// map.file; failed (the running filter kept) when the file is missing or damaged.
  pm::CommandResult localise_on_saved_map() {
    if (cfg.map_file.empty()) return pm::CommandResult::kUnsupported;
    mapio::PoleMap map;
    std::string err;
    if (mapio::load_map_file(cfg.map_file, &map, &err) != mapio::LoadStatus::kOk ||
        map.poles.empty() ||
        static_cast<int64_t>(map.poles.size()) > cfg.filter.localisation.map_capacity) {
      log_line("error",
               "localise on the saved map: " +
                   (err.empty() ? cfg.map_file + ": no poles or more than loc_map_capacity" : err));
      return pm::CommandResult::kFailed;
    }
    rt->finish();
    const est::Pose2 pose = filter->estimate().pose;
    auto loc = make_localiser(cfg.backend, cfg.filter, map, false, pose, &err);
    if (!loc) {
      log_line("error", "localise on the saved map: " + cfg.map_file + ": " + err);
      return pm::CommandResult::kFailed;
    }
    localiser = loc.get();
    rt->set_filter(loc.get());
    filter = std::move(loc);  // the old filter goes only after the runtime stopped using it
    ++filter_switches;
    log_line("info", "localising on " + cfg.map_file + " (" + std::to_string(map.poles.size()) +
                         " poles) from the current pose");
    return pm::CommandResult::kOk;
  }

  void run_commands() {
    if (!modbus_up) return;
    pm::Command c;
    while (server.poll_command(&c)) {
      ++commands;
      cmd_done_seq = c.seq;
      switch (c.code) {
        case pm::CommandCode::kResetFilter: {
          est::Pose2 p = cfg.filter.initial_pose;
          cmd_result = filter->reset(p) == est::Status::kOk ? pm::CommandResult::kOk
                                                            : pm::CommandResult::kFailed;
          break;
        }
        case pm::CommandCode::kResetAtPose: {
          const bool finite = std::isfinite(c.reset_x_m) && std::isfinite(c.reset_y_m) &&
                              std::isfinite(c.reset_theta_rad);
          est::Pose2 p;
          p.x_m = c.reset_x_m;
          p.y_m = c.reset_y_m;
          p.theta_rad =
              static_cast<float>(units::wrap_angle(static_cast<double>(c.reset_theta_rad)));
          cmd_result = finite && filter->reset(p) == est::Status::kOk ? pm::CommandResult::kOk
                                                                      : pm::CommandResult::kFailed;
          break;
        }
        case pm::CommandCode::kSaveMap:
          cmd_result = cfg.map_file.empty()         ? pm::CommandResult::kUnsupported
                       : save_map("modbus command") ? pm::CommandResult::kOk
                                                    : pm::CommandResult::kFailed;
          break;
        case pm::CommandCode::kLocaliseOnSavedMap:
          cmd_result = localise_on_saved_map();
          break;
        case pm::CommandCode::kNone:
          break;
      }
      log_line("info", std::string("modbus command ") + std::to_string(c.seq) + " " +
                           pm::to_string(c.code) + " -> " +
                           std::to_string(static_cast<unsigned>(cmd_result)));
      publish_snapshot();
    }
  }

  void poll_scanner(uint64_t now) {
    // The adapter reads only while poll() waits (a zero timeout would never read), so it gets
    // a short wait even during the handshake; the encoders' poll is the other wait of a turn.
    const hal::Status st =
        scanner->poll(&frame, scanner->streaming() ? kScanPollUs : kScanPollUs / 2);
    if (st == hal::Status::kOk) {
      last_scan_us = clock.now_us();
      const uint64_t stamp = frame.host_stamp_us != 0 ? frame.host_stamp_us : last_scan_us;
      read_encoders(now, 0);
      apply_wheels(stamp);  // increments of later instants wait for after this scan
      if (odometry_gap(stamp)) {
        ++scans_held;  // no motion known since the gap began: the scan would pull the pose back
        return;
      }
      pending_scan_rx_us = stamp;
      rt->on_raw_scan(frame, stamp);
      pending_scan_rx_us = 0;
      return;
    }
    if (st == hal::Status::kDisconnected && !bus_open) {
      // Both devices down: wait for the scanner's back-off rather than spin.
      const uint32_t r = scanner->retry_in_us();
      timespec ts{0, static_cast<long>((r > 0 && r < kScanPollUs ? r : kScanPollUs) * 1000u)};
      nanosleep(&ts, nullptr);
    }
  }

  json health() const {
    json j;
    const uint64_t now = clock.now_us();
    j["uptime_s"] = static_cast<double>(now - start_us) * 1e-6;
    const sick::SickDriverStats& s = scanner->detail();
    const sick::FramerStats& fs = scanner->framer_stats();
    j["lidar"] = {{"protocol", to_string(cfg.lidar.protocol)},
                  {"streaming", scanner->streaming()},
                  {"scans_ok", s.base.scans_ok},
                  {"scans_dropped", s.base.scans_dropped},
                  {"telegrams_rejected", s.base.telegrams_rejected},
                  {"bytes_discarded", s.base.bytes_discarded},
                  {"reconnects", s.base.reconnects},
                  {"watchdog_trips", s.base.watchdog_trips},
                  {"noisy_watchdog_trips", s.noisy_watchdog_trips},
                  {"disconnects", s.disconnects},
                  {"reconnect_failures", s.reconnect_failures},
                  {"reply_timeouts", s.reply_timeouts},
                  {"naks", s.naks},
                  {"decode_errors", s.decode_errors},
                  {"device_resets", s.device_resets},
                  {"open_failures", scanner_open_failures},
                  {"framer",
                   {{"telegrams", fs.telegrams},
                    {"rejected", fs.rejected},
                    {"bytes_discarded", fs.bytes_discarded},
                    {"oversize", fs.oversize},
                    {"false_lengths", fs.false_lengths}}},
                  {"faults", scan_fault_sum}};
    const ce::EncoderStats& e = encoder->stats();
    const hal::CanBusStats b = bus_open ? bus->stats() : hal::CanBusStats{};
    j["encoders"] = {{"bus_open", bus_open},
                     {"healthy", encoder->decoder().healthy()},
                     {"open_failures", bus_open_failures},
                     {"bus_failures", bus_failures},
                     {"increments", e.increments},
                     {"anchors", e.anchors},
                     {"resyncs", e.resyncs},
                     {"sync_frames", e.sync_frames},
                     {"sync_missed", e.sync_missed},
                     {"sync_duplicates", e.sync_duplicates},
                     {"sync_out_of_order", e.sync_out_of_order},
                     {"sync_malformed", e.sync_malformed},
                     {"incomplete_epochs", e.incomplete_epochs},
                     {"unpaired", e.unpaired},
                     {"stamp_not_advanced", e.stamp_not_advanced},
                     {"no_sync", e.no_sync},
                     {"ignored", e.ignored},
                     {"bus_errors", e.bus_errors},
                     {"ring_overflows", wheel_ring_overflows},
                     {"odometry_gaps", odometry_gaps},
                     {"scans_held_for_odometry", scans_held},
                     {"left", wheel_json(e.wheel[0])},
                     {"right", wheel_json(e.wheel[1])},
                     {"bus",
                      {{"rx_frames", b.rx_frames},
                       {"tx_frames", b.tx_frames},
                       {"rx_errors", b.rx_errors},
                       {"rx_overruns", b.rx_overruns},
                       {"bus_off_events", b.bus_off_events}}},
                     {"faults", enc_fault_sum}};
    if (gyro) {
      const cg::GyroStats& g = gyro->stats();
      j["gyro"] = {{"healthy", gyro->healthy()},
                   {"stale", gyro->stale()},
                   {"dead", gyro->dead()},
                   {"rate_frames", g.rate_frames},
                   {"samples", g.samples},
                   {"malformed", g.malformed},
                   {"duplicates", g.duplicates},
                   {"out_of_order", g.out_of_order},
                   {"same_stamp", g.same_stamp},
                   {"missing", g.missing},
                   {"implausible", g.implausible},
                   {"saturated", g.saturated},
                   {"stale_events", g.stale_events},
                   {"dead_events", g.dead_events},
                   {"boot_ups", g.boot_ups},
                   {"heartbeats", g.heartbeats},
                   {"untrusted", g.untrusted},
                   {"queue_overflows", gyro_tap->overflows()},
                   {"ring_overflows", gyro_ring_overflows},
                   {"bias_radps", rt->gyro_bias_radps()}};
    }
    const runtime::RuntimeStats& r = rt->stats();
    const est::FilterStats& f = filter->stats();
    const est::TrackQuality& tq = rt->track();
    j["track"] = {{"explained_ratio",
                   tq.judged ? nlohmann::json(tq.explained_ratio) : nlohmann::json(nullptr)},
                  {"degraded", tq.degraded},
                  {"episodes", tq.episodes},
                  {"scans_counted", tq.scans_counted},
                  {"scans_degraded", tq.scans_degraded}};
    j["filter"] = {{"backend", filter->backend_name()},
                   {"wheel_inputs", r.wheel_inputs},
                   {"twist_inputs", r.twist_inputs},
                   {"twist_queue_overflows", r.twist_queue_overflows},
                   {"gyro_inputs", r.gyro_inputs},
                   {"rejected_gyro", r.rejected_gyro},
                   {"gyro_fallback_steps", r.gyro_fallback_steps},
                   {"gyro_gaps", r.gyro_gaps},
                   {"gyro_bias_estimates", r.gyro_bias_estimates},
                   {"motion_steps", r.motion_steps},
                   {"scans", r.scans},
                   {"empty_scans", r.empty_scans},
                   {"odometry_only_steps", r.odometry_only_steps},
                   {"rejected_motion", r.rejected_motion},
                   {"rejected_scans", r.rejected_scans},
                   {"rejected_raw_scans", r.rejected_raw_scans},
                   {"overfull_scans", r.overfull_scans},
                   {"dropped_observations", r.dropped_observations},
                   {"extracted", r.extracted},
                   {"rejected_width", r.rejected_width},
                   {"rejected_narrow", r.rejected_narrow},
                   {"rejected_edge", r.rejected_edge},
                   {"rejected_range", r.rejected_range},
                   {"rejected_flush", r.rejected_flush},
                   {"invalid_beams", r.invalid_beams},
                   {"predictions", f.predictions},
                   {"updates", f.updates},
                   {"resamples", f.resamples},
                   {"rejected_inputs", f.rejected_inputs},
                   {"rejected_observations", f.rejected_observations},
                   {"map_full_drops", f.map_full_drops},
                   {"map_full_evictions", f.map_full_evictions},
                   {"landmarks", filter->estimate().landmark_count},
                   {"mode", localiser != nullptr ? "localisation" : "slam"},
                   {"switches", filter_switches}};
    if (localiser != nullptr) {
      const est::LocalizerState& ls = localiser->state();
      const est::LocalizerStats& lk = localiser->localizer_stats();
      j["filter"]["localisation"] = {
          {"global", ls.global},
          {"converged", ls.converged},
          {"ever_converged", ls.ever_converged},
          {"start_stamp_us", ls.start_stamp_us},
          {"converged_stamp_us", ls.converged_stamp_us},
          {"time_to_converge_s",
           ls.ever_converged
               ? json(static_cast<double>(ls.converged_stamp_us - ls.start_stamp_us) * 1e-6)
               : json(nullptr)},
          {"map_poles", ls.map_poles},
          {"match_fraction", ls.match_fraction},
          {"observations", lk.observations},
          {"matched_observations", lk.matched_observations},
          {"outlier_observations", lk.outlier_observations},
          {"restarts", lk.restarts},
          {"relocalisations", lk.relocalisations}};
    }
    j["latency_us"] = {{"count", latency.count()},
                       {"p50", latency.quantile_us(0.5)},
                       {"p99", latency.quantile_us(0.99)},
                       {"max", latency.max_us()}};
    json m;
    if (modbus_up) {
      const pm::ServerStats ms = server.stats();
      m = {{"port", server.port()},
           {"connections", ms.connections_accepted},
           {"requests", ms.requests},
           {"exceptions", ms.exceptions},
           {"clients_dropped", ms.dropped_bad_header + ms.dropped_mid_request + ms.dropped_timeout +
                                   ms.dropped_io_error},
           {"commands", commands}};
    }
    j["modbus"] = m;
    j["max_loop_turn_us"] = max_turn_us;
    j["publishes"] = publishes;
    j["trajectory_poses"] = tum_poses;
    j["map"] = {{"saves", map_saves}, {"failures", map_save_failures}};
    return j;
  }

  void print_health(const char* tag) const {
    std::printf("poleslamd: %s %s\n", tag, health().dump().c_str());
    std::fflush(stdout);
  }
};

Daemon::Daemon(const DaemonConfig& config) : impl_(new Impl(config)) {}
Daemon::~Daemon() {
  if (impl_ && impl_->modbus_up) impl_->server.stop();
}

bool Daemon::init(std::string* error) {
  return impl_->init(error);
}

std::string Daemon::health_json() const {
  return impl_->health().dump();
}

int Daemon::run(Signals& signals) {
  Impl& m = *impl_;
  m.start_us = m.clock.now_us();
  const auto status_us = static_cast<uint64_t>(m.cfg.status_period_s * 1e6);
  uint64_t next_status = m.start_us + status_us;
  const auto save_us = static_cast<uint64_t>(m.cfg.map_save_period_s * 1e6);
  uint64_t next_save = m.start_us + save_us;
  if (m.modbus_up) {
    log_line("info", "modbus: listening on " + m.cfg.modbus.server.bind_address + ":" +
                         std::to_string(m.server.port()));
  }
  m.publish_snapshot();
  uint64_t turn_start = m.clock.now_us();
  while (!signals.stop.load()) {
    uint64_t now = m.clock.now_us();
    if (now - turn_start > m.max_turn_us) m.max_turn_us = now - turn_start;
    turn_start = now;
    m.open_bus(now);
    // While the scanner streams, its poll is the loop's wait; otherwise the encoders' is.
    m.read_encoders(now, m.scanner->streaming() ? 0 : kScanPollUs / 2);
    m.poll_scanner(now);
    now = m.clock.now_us();
    m.apply_wheels(UINT64_MAX);
    m.rt->on_tick(now);
    m.run_commands();
    if (signals.save_map.exchange(false)) m.save_map("SIGUSR1");
    if (save_us > 0 && now >= next_save) {
      next_save = now + save_us;
      m.save_map("periodic");
    }
    if (now - m.last_publish_us >= kHeartbeatPublishUs) m.publish_snapshot();
    if (status_us > 0 && now >= next_status) {
      next_status = now + status_us;
      m.print_health("health");
    }
  }
  log_line("info", "shutting down");
  if (m.cfg.lidar.protocol == LidarProtocol::kLms2xx) {
    (void)static_cast<sick::Lms2xxScanner*>(m.scanner.get())->stop();
  } else {
    (void)static_cast<sick::ColaScanner*>(m.scanner.get())->stop();
  }
  m.rt->finish();
  m.save_map("shutdown");
  if (m.tum) m.tum_file.flush();
  if (m.modbus_up) {
    m.server.stop();
    m.modbus_up = false;
  }
  m.print_health("final");
  return 0;
}

}  // namespace poleslam::daemon
