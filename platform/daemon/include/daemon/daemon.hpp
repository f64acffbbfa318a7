// platform/daemon/daemon.hpp: the robot daemon's loop (`poleslamd`, docs/daemon.md).
//
// One thread drives everything but the Modbus server: it polls the wheel encoders (CAN) and the
// SICK scanner, feeds the runtime (platform/runtime: motion between scans, one filter step per
// scan, odometry-only steps when scans stop), publishes every estimate to the Modbus server and
// the TUM trajectory, runs the Modbus commands, saves the map and prints health lines.
//
// A dead device never ends the loop: the scanner adapter reconnects with back-off by itself;
// a CAN bus that cannot be opened or fails is reopened every second. Every retry is counted and
// shows in the health counters and the Modbus status word.
//
// Memory: devices, filter, latency histogram and buffers are allocated in init(); the loop
// itself allocates only for health lines and map files (host code around a fixed-memory step).
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>

#include "daemon/config.hpp"

namespace poleslam::daemon {

/// Flags the signal handlers set and the loop reads.
struct Signals {
  std::atomic<bool> stop{false};      ///< SIGINT / SIGTERM
  std::atomic<bool> save_map{false};  ///< SIGUSR1
};

/// Fixed-size latency histogram: 10 us bins up to 200 ms, and the maximum.
class LatencyHistogram {
 public:
  static constexpr uint32_t kBinUs = 10;
  static constexpr uint32_t kBins = 20000;
  void add(uint64_t us);
  uint64_t count() const { return count_; }
  uint64_t max_us() const { return max_us_; }
  /// Upper edge of the bin holding quantile q (0..1); 0 when empty.
  uint64_t quantile_us(double q) const;

 private:
  uint32_t bins_[kBins + 1] = {};  // last bin: beyond 200 ms
  uint64_t count_ = 0;
  uint64_t max_us_ = 0;
};

class Daemon {
 public:
  explicit Daemon(const DaemonConfig& config);
  ~Daemon();
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;

  /// Filter, Modbus server, trajectory file; devices are opened by run() (and retried there).
  /// @return false with *error (backend unavailable, port in use, trajectory not writable).
  bool init(std::string* error);
  /// Runs until signals.stop. Saves the map (when map.file is set) before returning.
  /// @return 0.
  int run(Signals& signals);

  /// One line of JSON with every counter (the periodic and the final health line).
  std::string health_json() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace poleslam::daemon
