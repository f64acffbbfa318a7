// `poleslam hil`: hardware-in-the-loop with emulated devices (docs/hil.md).
//
// One process plays the robot and the PLC; the unmodified `poleslamd` runs as a separate
// process on a generated configuration and sees only real OS transports:
//   simulator --(scans)--> CoLa B LIDAR emulator --TCP--> fault proxy --TCP--> poleslamd
//   simulator --(wheel angles)--> CAN encoder emulator --UDP CAN--> poleslamd
//   poleslamd --Modbus TCP--> this process as a PLC (pose, status word, commands)
// The simulator is paced to the wall clock; every encoder tick is stamped with CLOCK_MONOTONIC
// when it is sent, which is the clock the daemon stamps its TUM trajectory with, so the daemon's
// published trajectory is scored against the simulator's truth at the same instants.
//
// Faults (--faults, comma separated; T in simulated seconds, default 40 % into the run):
//   lidar-unplug[@T][:D]  the LIDAR cable pulled for D s (default 2): connection closed,
//                         connection attempts refused, then back
//   can-drop[:P]          each CAN frame lost with probability P (default 0.10)
//   lidar-corrupt[:P]     each LIDAR byte replaced with probability P (default 0.05)
//   lidar-corrupt-burst[:P[:L]]  a fraction P (0.05) of the LIDAR bytes replaced, in bursts of
//                         mean length L bytes (64): a Gilbert-Elliott channel
//   drive-silent[@T][:D]  the left drive sends nothing (TPDO, heartbeat) for D s (default 1)
//   gyro-silent[@T][:D]   the gyro (a world with one) sends nothing for D s (default 3: longer
//                         than the daemon's 2 s gyro stale timeout in HIL, so it goes stale)
//   daemon-kill[@T]       SIGKILL the daemon and start it again, localising on the map it saved
//                         last (map.save_period_s) from the pose the PLC read last; the robot
//                         waits until the new daemon answers (docs/hil.md)
// --localise-map FILE [--global]: the daemon localises on a saved map instead of mapping.
// --switch-to-localise-at T: at T the PLC sends "save map", then "localise on the saved map".
#include <modbus.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <mutex>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "command.hpp"
#include "emulators/byte_corruptor.hpp"
#include "emulators/can_encoder_emulator.hpp"
#include "emulators/can_gyro_emulator.hpp"
#include "emulators/sick_emulators.hpp"
#include "eval/score.hpp"
#include "logio/tum.hpp"
#include "mapio/map_file.hpp"
#include "modbus_server/register_map.hpp"
#include "pipeline/sim_setup.hpp"
#include "platform/pty.hpp"
#include "platform/udp_can_bus.hpp"
#include "platform/unique_fd.hpp"
#include "report.hpp"
#include "settings/filter_settings.hpp"
#include "sick_lidar/cola.hpp"
#include "sim/simulator.hpp"

namespace poleslam::cli {
namespace {

constexpr const char* kCmd = "hil";
namespace pm = poleslam::platform::modbus;
namespace em = poleslam::emulators;
namespace sick = poleslam::drivers::sick;
using nlohmann::json;

uint64_t mono_us() {
  return platform::monotonic_us();
}

void sleep_until_us(uint64_t t) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(t / 1000000u);
  ts.tv_nsec = static_cast<long>((t % 1000000u) * 1000u);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

// ---------------------------------------------------------------------------------------------
// Fault plan

struct FaultPlan {
  bool lidar_unplug = false;
  double unplug_at_s = -1.0, unplug_for_s = 2.0;
  double can_drop = 0.0;
  double lidar_corrupt = 0.0;
  double corrupt_burst_bytes = 1.0;  ///< 1: bytes hit independently
  bool drive_silent = false;
  double silent_at_s = -1.0, silent_for_s = 1.0;
  bool gyro_silent = false;
  double gyro_silent_at_s = -1.0, gyro_silent_for_s = 3.0;
  bool daemon_kill = false;
  double kill_at_s = -1.0;
  std::vector<std::string> names;
};

bool parse_number(const std::string& s, double lo, double hi, double* out) {
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || *end != '\0' || !std::isfinite(v) || v < lo || v > hi) return false;
  *out = v;
  return true;
}

bool parse_faults(const std::string& spec, FaultPlan* f, std::string* error) {
  std::stringstream ss(spec);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item.empty() || item == "none") continue;
    const size_t cut = item.find_first_of("@:");
    const std::string name = item.substr(0, cut);
    std::string at;
    std::vector<std::string> args;
    for (size_t p = cut; p != std::string::npos;) {
      const size_t next = item.find_first_of("@:", p + 1);
      const std::string v = item.substr(p + 1, next == std::string::npos ? next : next - p - 1);
      if (item[p] == '@') {
        at = v;
      } else {
        args.push_back(v);
      }
      p = next;
    }
    const size_t max_args = name == "lidar-corrupt-burst" ? 2 : 1;
    if (args.size() > max_args) {
      *error = "--faults '" + item + "': too many ':' arguments";
      return false;
    }
    double at_s = -1.0;
    if (!at.empty() && !parse_number(at, 0.0, 1e6, &at_s)) {
      *error = "--faults '" + item + "': @T must be seconds >= 0";
      return false;
    }
    auto number_arg = [&](double lo, double hi, double* out, size_t i = 0) {
      if (i >= args.size()) return true;
      if (parse_number(args[i], lo, hi, out)) return true;
      *error = "--faults '" + item + "': ':" + args[i] + "' is out of range";
      return false;
    };
    if (name == "lidar-unplug") {
      f->lidar_unplug = true;
      f->unplug_at_s = at_s;
      if (!number_arg(0.01, 600.0, &f->unplug_for_s)) return false;
    } else if (name == "can-drop") {
      f->can_drop = 0.10;
      if (!number_arg(0.0, 1.0, &f->can_drop)) return false;
    } else if (name == "lidar-corrupt") {
      f->lidar_corrupt = 0.05;
      f->corrupt_burst_bytes = 1.0;
      if (!number_arg(0.0, 1.0, &f->lidar_corrupt)) return false;
    } else if (name == "lidar-corrupt-burst") {
      f->lidar_corrupt = 0.05;
      f->corrupt_burst_bytes = 64.0;
      if (!number_arg(0.0, 0.99, &f->lidar_corrupt) ||
          !number_arg(1.0, 1e6, &f->corrupt_burst_bytes, 1))
        return false;
    } else if (name == "drive-silent") {
      f->drive_silent = true;
      f->silent_at_s = at_s;
      if (!number_arg(0.01, 600.0, &f->silent_for_s)) return false;
    } else if (name == "gyro-silent") {
      f->gyro_silent = true;
      f->gyro_silent_at_s = at_s;
      if (!number_arg(0.01, 600.0, &f->gyro_silent_for_s)) return false;
    } else if (name == "daemon-kill") {
      f->daemon_kill = true;
      f->kill_at_s = at_s;
    } else {
      *error = "--faults: unknown fault '" + name +
               "' (lidar-unplug, can-drop, lidar-corrupt, lidar-corrupt-burst, drive-silent, "
               "gyro-silent, daemon-kill, none)";
      return false;
    }
    f->names.push_back(item);
  }
  return true;
}

// ---------------------------------------------------------------------------------------------
// The LIDAR side: the simulator's latest scan for the emulator, and a TCP proxy that can unplug
// the cable and corrupt bytes.

/// Holds the scan the simulator produced last until the emulator takes it (once).
class MailboxScanSource final : public em::ScanSource {
 public:
  void put(const hal::ScanFrame& f) {
    std::lock_guard<std::mutex> lock(mu_);
    frame_ = f;
    fresh_ = true;
  }
  bool next_scan(hal::ScanFrame* out) override {
    std::lock_guard<std::mutex> lock(mu_);
    if (!fresh_) return false;
    *out = frame_;
    fresh_ = false;
    return true;
  }

 private:
  std::mutex mu_;
  hal::ScanFrame frame_;
  bool fresh_ = false;
};

int listen_loopback(uint16_t* port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (fd < 0) return -1;
  const int one = 1;
  (void)::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof(a);
  if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)) != 0 || ::listen(fd, 4) != 0 ||
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) != 0) {
    ::close(fd);
    return -1;
  }
  *port = ntohs(a.sin_port);
  return fd;
}

/// A free UDP or TCP port on 127.0.0.1 (bound and released; the daemon binds it next).
uint16_t free_port(int type) {
  platform::UniqueFd fd(::socket(AF_INET, type | SOCK_CLOEXEC, 0));
  if (!fd.valid()) return 0;
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof(a);
  if (::bind(fd.get(), reinterpret_cast<sockaddr*>(&a), sizeof(a)) != 0 ||
      ::getsockname(fd.get(), reinterpret_cast<sockaddr*>(&a), &len) != 0) {
    return 0;
  }
  return ntohs(a.sin_port);
}

/// The scan telegrams in the scanner's clean byte stream and how many of them the noise left
/// intact: what a receiver could decode at best (CoLa B framing, by the driver's own framer on
/// the bytes before corruption).
class TelegramTally {
 public:
  /// `clean` and `sent`: the same n bytes before and after corruption.
  void feed(const uint8_t* clean, const uint8_t* sent, size_t n) {
    for (size_t i = 0; i < n; ++i, ++pos_) {
      if (clean[i] != sent[i]) last_hit_ = pos_ + 1;
      const uint8_t* p = clean + i;
      size_t len = 1;  // one byte at a time: the event falls on the telegram's last byte
      if (framer_.feed(&p, &len) != sick::FrameEvent::kTelegram) continue;
      const sick::TelegramView t = framer_.telegram();
      static constexpr char kScan[] = "sSN LMDscandata ";
      if (t.size < sizeof(kScan) - 1 || std::memcmp(t.data, kScan, sizeof(kScan) - 1) != 0)
        continue;
      ++scans;
      const uint64_t first = pos_ + 1 - (t.size + 9);  // STX x4, LEN, payload, XOR
      if (last_hit_ <= first) ++intact;
    }
  }
  /// A new connection: a telegram torn by the old one is counted in neither.
  void reset() { framer_.reset(); }
  uint64_t scans = 0, intact = 0;

 private:
  sick::ColaBFramer framer_;
  uint64_t pos_ = 0;
  uint64_t last_hit_ = 0;  ///< 1 + position of the last corrupted byte (0: none yet)
};

class LidarProxy {
 public:
  struct Stats {
    std::atomic<uint64_t> connections{0}, refused{0}, unplugs{0}, bytes_up{0}, bytes_down{0},
        bytes_corrupted{0}, bursts{0}, scan_telegrams{0}, scan_telegrams_intact{0};
  };

  /// Corrupts a fraction `corrupt` of the scanner's bytes, in bursts of mean `burst_bytes`
  /// (1: independently; emulators::ByteCorruptor).
  LidarProxy(uint16_t upstream_port, double corrupt, double burst_bytes, uint64_t seed)
      : upstream_port_(upstream_port), noise_(corrupt, burst_bytes, seed) {}
  ~LidarProxy() { stop(); }

  bool start(std::string* error) {
    const int fd = listen_loopback(&port_);
    if (fd < 0) {
      *error = std::string("lidar proxy: listen: ") + std::strerror(errno);
      return false;
    }
    listen_.reset(fd);
    running_ = true;
    thread_ = std::thread([this] { run(); });
    return true;
  }
  void stop() {
    if (!running_.exchange(false)) return;
    if (thread_.joinable()) thread_.join();
  }
  uint16_t port() const { return port_; }
  /// Pull the cable for `for_us`: the connection drops, new ones are refused until then.
  void unplug(uint64_t for_us) { unplug_until_.store(mono_us() + for_us); }
  Stats stats;

 private:
  void run() {
    platform::UniqueFd down, up;
    uint8_t buf[8192], clean[8192];
    uint64_t seen_unplug = 0;
    while (running_.load()) {
      const uint64_t until = unplug_until_.load();
      const bool unplugged = mono_us() < until;
      if (until != seen_unplug && unplugged) {
        seen_unplug = until;
        ++stats.unplugs;
        down.reset();
        up.reset();
      }
      if (!down.valid()) {
        tally_.reset();
        if (platform::poll_readable(listen_.get(), 10000) <= 0) continue;
        const int c = ::accept4(listen_.get(), nullptr, nullptr, SOCK_CLOEXEC | SOCK_NONBLOCK);
        if (c < 0) continue;
        if (unplugged) {
          ::close(c);  // nobody on the other end of the cable
          ++stats.refused;
          continue;
        }
        down.reset(c);
        up.reset(connect_upstream());
        if (!up.valid()) {
          down.reset();
          continue;
        }
        ++stats.connections;
      }
      pollfd p[2] = {{down.get(), POLLIN, 0}, {up.get(), POLLIN, 0}};
      if (::poll(p, 2, 10) <= 0) continue;
      bool broken = false;
      if (p[0].revents != 0) {  // daemon -> scanner: commands, passed unchanged
        const ssize_t n = ::recv(down.get(), buf, sizeof(buf), 0);
        if (n <= 0 && !(n < 0 && (errno == EAGAIN || errno == EINTR))) broken = true;
        if (n > 0) {
          stats.bytes_up += static_cast<uint64_t>(n);
          broken = !send_all(up.get(), buf, static_cast<size_t>(n));
        }
      }
      if (!broken && p[1].revents != 0) {  // scanner -> daemon: the bytes the noise hits
        const ssize_t n = ::recv(up.get(), buf, sizeof(buf), 0);
        if (n <= 0 && !(n < 0 && (errno == EAGAIN || errno == EINTR))) broken = true;
        if (n > 0) {
          std::memcpy(clean, buf, static_cast<size_t>(n));
          stats.bytes_corrupted += noise_.apply(buf, static_cast<size_t>(n));
          stats.bursts = noise_.bursts();
          tally_.feed(clean, buf, static_cast<size_t>(n));
          stats.scan_telegrams = tally_.scans;
          stats.scan_telegrams_intact = tally_.intact;
          stats.bytes_down += static_cast<uint64_t>(n);
          broken = !send_all(down.get(), buf, static_cast<size_t>(n));
        }
      }
      if (broken) {
        down.reset();
        up.reset();
      }
    }
  }
  int connect_upstream() {
    const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (fd < 0) return -1;
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = htons(upstream_port_);
    if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)) != 0) {
      ::close(fd);
      return -1;
    }
    const int one = 1;
    (void)::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof(one));
    (void)::fcntl(fd, F_SETFL, O_NONBLOCK);
    return fd;
  }
  static bool send_all(int fd, const uint8_t* p, size_t n) {
    const uint64_t end = mono_us() + 200000;
    while (n > 0) {
      const ssize_t k = ::send(fd, p, n, MSG_NOSIGNAL);
      if (k > 0) {
        p += k;
        n -= static_cast<size_t>(k);
        continue;
      }
      if (k < 0 && errno != EAGAIN && errno != EINTR) return false;
      if (mono_us() > end) return false;
      pollfd w{fd, POLLOUT, 0};
      (void)::poll(&w, 1, 5);
    }
    return true;
  }

  uint16_t upstream_port_;
  em::ByteCorruptor noise_;  ///< used by the proxy thread only
  TelegramTally tally_;      ///< likewise
  platform::UniqueFd listen_;
  uint16_t port_ = 0;
  std::atomic<bool> running_{false};
  std::atomic<uint64_t> unplug_until_{0};
  std::thread thread_;
};

// ---------------------------------------------------------------------------------------------
// The PLC: a Modbus TCP client reading the pose and status word, writing commands.

struct PlcRead {
  uint64_t at_us = 0;
  uint16_t status = 0;
  uint16_t cmd_accepted = 0, cmd_done = 0, cmd_result = 0;
  double x_m = 0, y_m = 0, theta_rad = 0;
};

class Plc {
 public:
  explicit Plc(uint16_t port) : port_(port) {}
  ~Plc() { close(); }
  bool read(PlcRead* r) {
    if (!connect()) return false;
    uint16_t regs[pm::ir::kCount];
    if (modbus_read_input_registers(ctx_, 0, pm::ir::kCount, regs) != pm::ir::kCount) {
      ++failures;
      close();
      return false;
    }
    ++reads;
    r->at_us = mono_us();
    r->status = regs[pm::ir::kStatus];
    r->cmd_accepted = regs[pm::ir::kCmdAcceptedSeq];
    r->cmd_done = regs[pm::ir::kCmdDoneSeq];
    r->cmd_result = regs[pm::ir::kCmdResult];
    r->x_m = pm::unpack_f32(&regs[pm::ir::kXF32], pm::WordOrder::kABCD);
    r->y_m = pm::unpack_f32(&regs[pm::ir::kYF32], pm::WordOrder::kABCD);
    r->theta_rad = pm::unpack_f32(&regs[pm::ir::kThetaF32], pm::WordOrder::kABCD);
    return true;
  }
  /// Writes the reset-at-pose arguments, then the command. @return false on a Modbus error.
  bool reset_at(double x, double y, double theta) {
    if (!connect()) return false;
    uint16_t args[6];
    pm::pack_f32(static_cast<float>(x), pm::WordOrder::kABCD, &args[0]);
    pm::pack_f32(static_cast<float>(y), pm::WordOrder::kABCD, &args[2]);
    pm::pack_f32(static_cast<float>(theta), pm::WordOrder::kABCD, &args[4]);
    if (modbus_write_registers(ctx_, pm::hr::kResetXF32, 6, args) != 6 ||
        modbus_write_register(ctx_, pm::hr::kCommand,
                              static_cast<uint16_t>(pm::CommandCode::kResetAtPose)) != 1) {
      ++failures;
      close();
      return false;
    }
    return true;
  }
  /// Writes a command without arguments (save map, localise on the saved map).
  bool command(pm::CommandCode code) {
    if (!connect()) return false;
    if (modbus_write_register(ctx_, pm::hr::kCommand, static_cast<uint16_t>(code)) != 1) {
      ++failures;
      close();
      return false;
    }
    return true;
  }
  void close() {
    if (ctx_ != nullptr) {
      modbus_close(ctx_);
      modbus_free(ctx_);
      ctx_ = nullptr;
    }
  }
  uint64_t reads = 0, failures = 0, connects = 0;

 private:
  bool connect() {
    if (ctx_ != nullptr) return true;
    ctx_ = modbus_new_tcp("127.0.0.1", port_);
    if (ctx_ == nullptr) return false;
    (void)modbus_set_response_timeout(ctx_, 0, 200000);
    if (modbus_connect(ctx_) != 0) {
      modbus_free(ctx_);
      ctx_ = nullptr;
      ++failures;
      return false;
    }
    ++connects;
    return true;
  }
  uint16_t port_;
  modbus_t* ctx_ = nullptr;
};

const char* const kStatusNames[16] = {
    "pose_valid",    "filter_ok", "neff_low",  "encoders_ok",    "scanner_ok", "encoder_fault",
    "scanner_fault", "map_full",  "map_saved", "bit9",           "bit10",      "bit11",
    "bit12",         "simulated", "stale",     "never_published"};

// ---------------------------------------------------------------------------------------------
// The daemon process

pid_t spawn_daemon(const std::string& exe, const std::string& config, const std::string& traj,
                   const std::string& log) {
  const pid_t pid = ::fork();
  if (pid != 0) return pid;  // parent (or -1)
  const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd >= 0) {
    (void)::dup2(fd, STDOUT_FILENO);
    (void)::dup2(fd, STDERR_FILENO);
  }
  ::execl(exe.c_str(), "poleslamd", "--config", config.c_str(), "--trajectory", traj.c_str(),
          static_cast<char*>(nullptr));
  std::fprintf(stderr, "poleslam hil: exec %s: %s\n", exe.c_str(), std::strerror(errno));
  ::_exit(127);
}

/// @return true when `pid` has exited (status in *status).
bool reaped(pid_t pid, int* status) {
  return ::waitpid(pid, status, WNOHANG) == pid;
}

/// SIGTERM, then wait up to 10 s (SIGKILL after). @return the exit status word.
int terminate(pid_t pid, bool* clean) {
  int status = 0;
  (void)::kill(pid, SIGTERM);
  const uint64_t end = mono_us() + 10000000u;
  while (!reaped(pid, &status)) {
    if (mono_us() > end) {
      (void)::kill(pid, SIGKILL);
      (void)::waitpid(pid, &status, 0);
      *clean = false;
      return status;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  *clean = WIFEXITED(status) && WEXITSTATUS(status) == 0;
  return status;
}

std::string self_dir() {
  char buf[4096];
  const ssize_t n = ::readlink("/proc/self/exe", buf, sizeof(buf) - 1);
  if (n <= 0) return ".";
  buf[n] = '\0';
  std::string p(buf);
  const size_t slash = p.rfind('/');
  return slash == std::string::npos ? "." : p.substr(0, slash);
}

/// The last "poleslamd: final {...}" (or else "health") JSON line of the daemon's log.
json last_health(const std::string& log) {
  std::ifstream in(log);
  std::string line;
  json best;
  bool final_seen = false;
  while (std::getline(in, line)) {
    for (const char* tag : {"poleslamd: final ", "poleslamd: health "}) {
      if (line.rfind(tag, 0) != 0) continue;
      const bool is_final = std::strstr(tag, "final") != nullptr;
      if (final_seen && !is_final) continue;
      json j = json::parse(line.substr(std::strlen(tag)), nullptr, false);
      if (!j.is_discarded()) {
        best = j;
        final_seen = final_seen || is_final;
      }
    }
  }
  return best;
}

bool write_text(const std::string& path, const std::string& text, std::string* error) {
  std::ofstream out(path, std::ios::trunc);
  out << text;
  out.flush();
  if (!out) {
    *error = "cannot write '" + path + "'";
    return false;
  }
  return true;
}

struct DaemonPorts {
  uint16_t lidar = 0, can_daemon = 0, can_hil = 0, modbus = 0;
};

/// How the daemon starts: SLAM, or localisation on `map_file` (tracking from the filter's
/// initial pose, or global).
struct DaemonStart {
  std::string map_file;  ///< empty: SLAM
  bool global = false;
};

/// The gyro a world with a `gyro:` section gets in hardware-in-the-loop runs.
constexpr em::CanGyroEmulatorConfig kHilGyro{0x185, 0, 16, 1.7453292519943295e-4, 1, 2};

std::string daemon_config(const sim::WorldConfig& world, const estimator::FilterConfig& fc,
                          const DaemonPorts& p, const std::string& map_file, double speed,
                          double odometry_publish_s, const DaemonStart& start) {
  const estimator::ReflectorConfig rc = pipeline::reflector_config_for_world(world);
  const double cpr = world.robot.encoder_counts_per_rev;
  const double period_s = world.robot.control_period_s / speed;
  std::ostringstream y;
  y.precision(9);
  y << "# generated by poleslam hil\n"
    << "lidar:\n  protocol: cola-b\n  host: 127.0.0.1\n  port: " << p.lidar
    << "\n  rssi_reflective_threshold: 500\n  watchdog_s: 0.5\n  reply_timeout_s: 0.5\n"
    << "  backoff_initial_s: 0.05\n  backoff_max_s: 0.5\n"
    << "encoders:\n  transport: udp\n  bind_address: 127.0.0.1\n  bind_port: " << p.can_daemon
    << "\n  peer_address: 127.0.0.1\n  peer_port: " << p.can_hil
    << "\n  pairing: sync\n  expected_period_s: "
    << period_s
    // 32-bit positions are absolute: a drive silent for less than the stale timeout is bridged
    // by the next pair (the daemon holds scans meanwhile, runtime.max_odometry_gap_s).
    << "\n  stale_timeout_s: 2.0\n  heartbeat_timeout_s: 2.0\n"
    // This process sends a late tick's frames at once, so SYNCs arrive bunched when the host is
    // busy (a real bus has the producer's steady period): a slack of ~5 ticks of rotation keeps
    // that from reading as a jump.
    << "  jump_slack_rad: "
    << 5.0 * world.robot.max_speed_mps / world.robot.wheel_radius_m * period_s << "\n"
    << "  left: {node_id: 1, counts_per_rev: " << cpr << ", direction: 1}\n"
    << "  right: {node_id: 2, counts_per_rev: " << cpr << ", direction: -1}\n";
  if (world.gyro.enabled) {
    // The emulated gyro (kHilGyro): a rate TPDO per tick on the same bus, with a sequence byte.
    y << "gyro:\n  cob_id: " << kHilGyro.cob_id
      << "\n  rate_bits: 16\n  rate_lsb_radps: " << kHilGyro.rate_lsb_radps
      << "\n  sequence_byte: " << int{kHilGyro.sequence_byte}
      << "\n  node_id: 0\n  stale_timeout_s: 2.0\n";
  }
  y << "extraction:\n  pole_radius_m: " << rc.pole_radius_m << "\n  max_range_m: " << rc.max_range_m
    << "\n"
    << "backend: cpu\n"
    << "runtime:\n  motion: per_scan\n  odometry_only_after_s: "
    << (odometry_publish_s >= 0.0 ? odometry_publish_s : 1.5 * period_s)
    << "\n  max_odometry_gap_s: " << 5 * period_s << "\n"
    << "modbus:\n  bind_address: 127.0.0.1\n  port: " << p.modbus
    << "\n  fault_hold_s: 1.0\n"
    // Saved every 5 s too: a daemon killed without warning restarts on a recent map.
    << "map:\n  file: " << map_file << "\n  save_period_s: 5\n"
    << "logging:\n  status_period_s: 5\n";
  if (!start.map_file.empty()) {
    y << "start:\n  mode: localise\n  map_file: " << start.map_file
      << "\n  global: " << (start.global ? "true" : "false") << "\n";
  }
  // The filter: every setting, through the same writer `poleslam config --yaml` uses.
  y << settings::to_yaml(fc);
  return y.str();
}

// ---------------------------------------------------------------------------------------------

int run_hil(int argc, char** argv) {
  CLI::App app{
      "Hardware-in-the-loop: the simulator, emulated LIDAR and CAN drives, and poleslamd "
      "as a separate process over real OS transports; the published trajectory scored "
      "against truth (docs/hil.md)",
      "poleslam hil"};
  std::string world_file, faults_spec, daemon_exe, workdir;
  DaemonStart start;
  double switch_at_s = -1.0;
  uint64_t seed = 1;
  int particles = 0;
  double duration_s = 0.0, speed = 1.0, odometry_publish_s = -1.0;
  bool json_out = false, keep = false;
  app.add_option("--world", world_file, "world YAML (default: the built-in laboratory hall)");
  app.add_option("--faults", faults_spec,
                 "comma-separated faults: lidar-unplug[@T][:D], can-drop[:P], lidar-corrupt[:P], "
                 "lidar-corrupt-burst[:P[:L]], drive-silent[@T][:D], gyro-silent[@T][:D], "
                 "daemon-kill[@T], none (T "
                 "simulated s, default 40 % in; L mean burst bytes)");
  app.add_option("--duration", duration_s, "simulated seconds to drive (0: the whole path)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--speed", speed, "simulated seconds per wall second")
      ->check(CLI::Range(0.1, 4.0));
  app.add_option("--seed", seed, "simulator and filter seed");
  app.add_option("--odometry-publish", odometry_publish_s,
                 "the daemon's runtime.odometry_only_after_s (default: 1.5 encoder periods, the "
                 "PLC reads a pose at the encoder rate)")
      ->check(CLI::Range(0.0, 60.0));
  app.add_option("--particles", particles, "filter particles (0: the setting's default)")
      ->check(CLI::Range(0, 100000));
  app.add_option("--daemon", daemon_exe, "poleslamd to run (default: next to this program)");
  app.add_option("--workdir", workdir,
                 "folder for the generated config, logs, trajectories, map (kept; default: a "
                 "temporary folder, removed)");
  app.add_flag("--keep", keep, "keep the temporary folder");
  app.add_option("--localise-map", start.map_file,
                 "the daemon localises on this saved map (start.mode: localise) instead of "
                 "mapping; e.g. from `poleslam sim --save-map`");
  app.add_flag("--global", start.global, "with --localise-map: unknown start pose (start.global)");
  app.add_option("--switch-to-localise-at", switch_at_s,
                 "at this simulated second the PLC sends \"save map\", then \"localise on the "
                 "saved map\" (Modbus commands 2 and 3)")
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--json", json_out, "print one JSON object as the last line of stdout");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return parse_exit(app, e);
  }

  FaultPlan faults;
  std::string error;
  if (start.global && start.map_file.empty()) {
    return fail(kCmd, "--global needs --localise-map", kExitUsage);
  }
  if (!parse_faults(faults_spec, &faults, &error)) return fail(kCmd, error, kExitUsage);
  sim::WorldConfig world = sim::default_world();
  if (!world_file.empty() && !sim::load_world(world_file, &world, &error)) {
    return fail(kCmd, error, kExitUsage);
  }
  if (!sim::validate_world(world, &error)) return fail(kCmd, "world: " + error, kExitUsage);
  if (faults.gyro_silent && !world.gyro.enabled) {
    return fail(kCmd, "--faults gyro-silent: the world has no gyro (a gyro: section)", kExitUsage);
  }
  if (daemon_exe.empty()) daemon_exe = self_dir() + "/poleslamd";
  if (::access(daemon_exe.c_str(), X_OK) != 0) {
    return fail(kCmd, "daemon '" + daemon_exe + "' is not executable (--daemon PATH)");
  }
  bool temp_dir = false;
  if (workdir.empty()) {
    char tmpl[] = "/tmp/poleslam_hil_XXXXXX";
    if (::mkdtemp(tmpl) == nullptr)
      return fail(kCmd, std::string("mkdtemp: ") + std::strerror(errno));
    workdir = tmpl;
    temp_dir = !keep;
  } else if (::mkdir(workdir.c_str(), 0755) != 0 && errno != EEXIST) {
    return fail(kCmd, "--workdir " + workdir + ": " + std::strerror(errno));
  }

  // The start pose: the simulator's first truth pose (as `sim` does).
  estimator::FilterConfig fc = pipeline::filter_config_for_world(world);
  {
    sim::Simulator probe(world, seed);
    sim::SimTick t0;
    if (!probe.next(&t0)) return fail(kCmd, "the world cannot be simulated");
    fc.initial_pose.x_m = static_cast<float>(t0.truth_x_m);
    fc.initial_pose.y_m = static_cast<float>(t0.truth_y_m);
    fc.initial_pose.theta_rad = static_cast<float>(t0.truth_theta_rad);
  }
  fc.seed = seed;
  if (particles > 0) fc.particles = particles;
  // A robot with a gyro turns by it (the daemon reads it from the encoders' bus).
  if (world.gyro.enabled) fc.geometry.gyro_turn = true;

  // Devices.
  MailboxScanSource mailbox;
  em::ColaEmulator::Options eo;
  eo.variant = em::ColaEmulator::Variant::kB;
  eo.scan_period_us = 2000;  // polls the mailbox; a scan leaves within 2 ms of the simulator's
  em::ColaEmulator lidar(mailbox, eo);
  if (lidar.start() != hal::Status::kOk) return fail(kCmd, "LIDAR emulator: cannot listen");
  LidarProxy proxy(lidar.port(), faults.lidar_corrupt, faults.corrupt_burst_bytes, seed ^ 0x5eedu);
  if (!proxy.start(&error)) return fail(kCmd, error);

  DaemonPorts ports;
  ports.lidar = proxy.port();
  ports.can_daemon = free_port(SOCK_DGRAM);
  ports.modbus = free_port(SOCK_STREAM);
  platform::UdpCanBus can;
  platform::UdpCanConfig uc;
  uc.peer_port = ports.can_daemon;
  if (ports.can_daemon == 0 || ports.modbus == 0 || can.open(uc) != hal::Status::kOk) {
    return fail(kCmd, "cannot open the UDP CAN transport or find free ports");
  }
  ports.can_hil = can.local_port();
  em::CanEncoderEmulatorConfig ec;
  ec.left.counts_per_rev = world.robot.encoder_counts_per_rev;
  ec.right.counts_per_rev = world.robot.encoder_counts_per_rev;
  ec.right.direction = -1;
  ec.heartbeat_period_us = 100000;
  em::CanEncoderEmulator encoders(ec);
  em::CanGyroEmulator gyro(kHilGyro);

  const std::string config_path = workdir + "/poleslamd.yaml";
  const std::string map_path = workdir + "/site.map";
  const std::string log_path = workdir + "/poleslamd.log";
  if (!write_text(config_path,
                  daemon_config(world, fc, ports, map_path, speed, odometry_publish_s, start),
                  &error)) {
    return fail(kCmd, error);
  }
  std::vector<std::string> trajectories;
  trajectories.push_back(workdir + "/trajectory.0.tum");
  pid_t daemon = spawn_daemon(daemon_exe, config_path, trajectories.back(), log_path);
  if (daemon < 0) return fail(kCmd, std::string("fork: ") + std::strerror(errno));

  Plc plc(ports.modbus);
  PlcRead rd;
  auto wait_ready = [&](uint64_t budget_us) {
    const uint64_t end = mono_us() + budget_us;
    int st = 0;
    while (mono_us() < end) {
      if (reaped(daemon, &st)) return false;
      if (plc.read(&rd) && (rd.status & pm::status_bits::kNeverPublished) == 0) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
  };
  int daemon_status = 0;
  bool daemon_died = false;
  if (!wait_ready(15000000u)) {
    if (!reaped(daemon, &daemon_status)) {
      (void)::kill(daemon, SIGKILL);
      (void)::waitpid(daemon, &daemon_status, 0);
    }
    return fail(kCmd, "poleslamd did not come up (log: " + log_path + ")");
  }

  // The run.
  sim::Simulator simulator(world, seed);
  const double period_s = world.robot.control_period_s;
  const auto wall_period_us = static_cast<uint64_t>(std::llround(period_s / speed * 1e6));
  const uint64_t ticks_per_scan = std::max<uint64_t>(
      1, static_cast<uint64_t>(std::llround(world.lidar.scan_period_s / period_s)));
  const double end_s = duration_s > 0.0 ? duration_s : 1e12;
  const double path_s = simulator.path_length_m() / std::max(1e-6, world.robot.max_speed_mps);
  auto default_at = [&](double at) { return at >= 0.0 ? at : 0.4 * std::min(end_s, path_s); };
  faults.unplug_at_s = default_at(faults.unplug_at_s);
  faults.silent_at_s = default_at(faults.silent_at_s);
  faults.gyro_silent_at_s = default_at(faults.gyro_silent_at_s);
  faults.kill_at_s = default_at(faults.kill_at_s);

  std::mt19937_64 drop_rng(seed ^ 0xc0ffeeu);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::vector<eval::TimedPose> truth, plc_poses;
  truth.reserve(20000);
  uint64_t can_sent = 0, can_dropped = 0, can_send_failures = 0, ticks = 0, scans = 0;
  uint64_t gyro_silent_ticks = 0;
  uint64_t late_ticks = 0, max_late_us = 0;
  uint64_t plc_status_or = 0, plc_bits[16] = {}, plc_tallied = 0;
  uint64_t plc_flips[16] = {};  // tallied reads whose bit differs from the read before
  int plc_last_status = -1;
  constexpr double kWarmupS = 2.0;
  bool unplug_done = false, silent_done = false, kill_done = false;
  bool frozen = false;
  uint64_t frozen_ticks = 0, restart_ready_us = 0, reseed_seq = 0;
  double kill_pose[3] = {0, 0, 0};
  int restarts = 0;
  bool restart_on_map = false;
  size_t restart_map_poles = 0;
  // The PLC's switch to localisation: 0 not yet, 1 save sent, 2 localise sent, 3 done.
  int switch_state = 0;
  uint16_t switch_seq = 0, switch_save_result = 0, switch_result = 0;
  uint64_t switch_done_us = 0;
  sim::SimTick tick;
  hal::ScanFrame last_scan;
  bool have_tick = false;
  hal::CanFrame frames[em::CanEncoderEmulator::kMaxFramesPerStep];
  const uint64_t t0 = mono_us();
  for (uint64_t k = 0;; ++k) {
    const uint64_t due_us = t0 + k * wall_period_us;
    sleep_until_us(due_us);
    const uint64_t now = mono_us();
    // A busy host can wake this process late: then a late tick goes out at once (counted).
    if (now - due_us > wall_period_us) ++late_ticks;
    if (now - due_us > max_late_us) max_late_us = now - due_us;
    if (!frozen) {
      if (!simulator.next(&tick)) break;
      have_tick = true;
      if (static_cast<double>(tick.stamp_us) * 1e-6 > end_s) break;
      if (tick.has_scan) {
        last_scan = simulator.scan();
        mailbox.put(last_scan);
        ++scans;
      }
    } else {
      ++frozen_ticks;
      if (frozen_ticks % ticks_per_scan == 0) mailbox.put(last_scan);  // the robot stands
    }
    ++ticks;
    em::EncoderSample sample = em::sample_from_tick(tick);
    sample.stamp_us = now;
    size_t n = encoders.step(sample, frames, em::CanEncoderEmulator::kMaxFramesPerStep);
    const double tick_s = static_cast<double>(tick.stamp_us) * 1e-6;
    const bool gyro_quiet = faults.gyro_silent && tick_s >= faults.gyro_silent_at_s &&
                            tick_s < faults.gyro_silent_at_s + faults.gyro_silent_for_s;
    if (gyro_quiet) ++gyro_silent_ticks;
    if (world.gyro.enabled && !gyro_quiet && n < em::CanEncoderEmulator::kMaxFramesPerStep) {
      // The tick's reading (0 while the robot is held still), on the bus with the drives'.
      frames[n++] = gyro.frame(frozen ? 0.0 : tick.gyro_radps, now);
    }
    for (size_t i = 0; i < n; ++i) {
      if (faults.can_drop > 0.0 && uni(drop_rng) < faults.can_drop) {
        ++can_dropped;
        continue;
      }
      if (can.send(frames[i], 1000) == hal::Status::kOk) {
        ++can_sent;
      } else {
        ++can_send_failures;
      }
    }
    truth.push_back({now, tick.truth_x_m, tick.truth_y_m, tick.truth_theta_rad});

    const double sim_s = static_cast<double>(tick.stamp_us) * 1e-6;
    if (faults.lidar_unplug && !unplug_done && sim_s >= faults.unplug_at_s) {
      proxy.unplug(static_cast<uint64_t>(faults.unplug_for_s * 1e6));
      unplug_done = true;
    }
    if (faults.drive_silent && !silent_done && sim_s >= faults.silent_at_s) {
      em::FaultSpec f;
      f.kind = em::InjectedFault::kSilence;
      f.side = 0;
      f.at_tick = encoders.ticks();
      f.ticks = static_cast<uint32_t>(std::llround(faults.silent_for_s / period_s));
      (void)encoders.inject(f);
      silent_done = true;
    }
    if (faults.daemon_kill && !kill_done && sim_s >= faults.kill_at_s) {
      // The PLC's last pose, then the crash; the robot stops until the daemon is back.
      if (plc.read(&rd)) {
        kill_pose[0] = rd.x_m;
        kill_pose[1] = rd.y_m;
        kill_pose[2] = rd.theta_rad;
      }
      (void)::kill(daemon, SIGKILL);
      (void)::waitpid(daemon, &daemon_status, 0);
      plc.close();
      // The new daemon localises on the map the killed one saved last (periodically), from the
      // PLC's last pose; with no map saved yet it starts fresh and the PLC re-seeds it.
      restart_on_map = ::access(map_path.c_str(), R_OK) == 0;
      std::string restart_config = config_path;
      if (restart_on_map) {
        estimator::FilterConfig rc = fc;
        rc.initial_pose.x_m = static_cast<float>(kill_pose[0]);
        rc.initial_pose.y_m = static_cast<float>(kill_pose[1]);
        rc.initial_pose.theta_rad = static_cast<float>(kill_pose[2]);
        // The PLC's pose is older than the kill (a publish period plus the latency; more when
        // the host stalls): start the cloud spread so that the map can pull it onto the truth
        // (with no spread a standing robot's particles never move off a wrong start).
        rc.initial_sigma_xy_m = std::max(rc.initial_sigma_xy_m, 0.05f);
        rc.initial_sigma_theta_rad = std::max(rc.initial_sigma_theta_rad, 0.02f);
        restart_config = workdir + "/poleslamd.restart.yaml";
        const std::string restart_map = workdir + "/site.restart.map";
        // A copy: the new daemon saves to map.file too, over the map it started from.
        std::string copy_error;
        mapio::PoleMap last;
        if (mapio::load_map_file(map_path, &last, &copy_error) != mapio::LoadStatus::kOk ||
            !mapio::save_map_file(restart_map, last, &copy_error) ||
            !write_text(restart_config,
                        daemon_config(world, rc, ports, map_path, speed, odometry_publish_s,
                                      DaemonStart{restart_map, false}),
                        &copy_error)) {
          std::fprintf(stderr, "poleslam hil: restart on the saved map: %s\n", copy_error.c_str());
          restart_on_map = false;
          restart_config = config_path;
        } else {
          restart_map_poles = last.poles.size();
        }
      }
      trajectories.push_back(workdir + "/trajectory." + std::to_string(++restarts) + ".tum");
      daemon = spawn_daemon(daemon_exe, restart_config, trajectories.back(), log_path);
      kill_done = true;
      frozen = true;
      frozen_ticks = 0;
      reseed_seq = 0;
    }
    if (frozen && k % 5 == 0 && plc.read(&rd) &&
        (rd.status & pm::status_bits::kNeverPublished) == 0) {
      // The restarted daemon is up. On the saved map it started from the PLC's last pose and
      // the robot drives on; a fresh one is re-seeded where the robot stands first.
      if (restart_on_map) {
        frozen = false;
        restart_ready_us = mono_us();
      } else if (reseed_seq == 0) {
        if (plc.reset_at(kill_pose[0], kill_pose[1], kill_pose[2]) && plc.read(&rd)) {
          reseed_seq = rd.cmd_accepted;
        }
      } else if (rd.cmd_done == reseed_seq && rd.cmd_result == 1) {
        frozen = false;
        restart_ready_us = mono_us();
      }
    }
    if (switch_at_s >= 0.0 && !frozen && switch_state < 3 && sim_s >= switch_at_s &&
        plc.read(&rd)) {
      // Each command is sent once the previous one is done (cmd_done_seq caught up).
      if (switch_state == 0 || rd.cmd_done == switch_seq) {
        if (switch_state == 1) switch_save_result = rd.cmd_result;
        if (switch_state == 2) {
          switch_result = rd.cmd_result;
          switch_done_us = mono_us();
          switch_state = 3;
        } else if (plc.command(switch_state == 0 ? pm::CommandCode::kSaveMap
                                                 : pm::CommandCode::kLocaliseOnSavedMap) &&
                   plc.read(&rd)) {
          switch_seq = rd.cmd_accepted;
          ++switch_state;
        }
      }
    }
    if (!frozen && k % 5 == 0 && plc.read(&rd)) {  // the PLC's 10 Hz poll
      plc_poses.push_back({rd.at_us, rd.x_m, rd.y_m, rd.theta_rad});
      // The status word is tallied after a warm-up: the first heartbeat and SYNC epoch of a
      // start are counted as encoder faults by the decoder (they are, briefly).
      if (sim_s >= kWarmupS) {
        ++plc_tallied;
        plc_status_or |= rd.status;
        for (int b = 0; b < 16; ++b) plc_bits[b] += (rd.status >> b) & 1u;
        if (plc_last_status >= 0) {
          const unsigned changed = static_cast<unsigned>(plc_last_status) ^ rd.status;
          for (int b = 0; b < 16; ++b) plc_flips[b] += (changed >> b) & 1u;
        }
        plc_last_status = rd.status;
      }
    }
    if (!daemon_died && reaped(daemon, &daemon_status)) daemon_died = true;  // never expected
  }
  const uint64_t wall_us = mono_us() - t0;
  // Save the map over Modbus as a PLC would, then stop the daemon cleanly.
  bool clean = false;
  if (!daemon_died) {
    (void)terminate(daemon, &clean);
  }
  lidar.stop();
  proxy.stop();
  can.close();

  // Score the published trajectory (every daemon instance's file).
  std::vector<eval::TimedPose> est, est_after_restart, est_converged, est_after_switch;
  uint64_t unscored_before_reseed = 0;
  const json health = last_health(log_path);
  // A localising daemon's poses from its first converged update on (global start: the
  // convergence is scored apart from the tracking).
  uint64_t converged_us = 0;
  const bool localised = health.contains("filter") && health["filter"].contains("localisation");
  if (localised && restarts == 0 && health["filter"]["localisation"]["ever_converged"] == true) {
    converged_us = health["filter"]["localisation"]["converged_stamp_us"].get<uint64_t>();
  }
  for (size_t i = 0; i < trajectories.size(); ++i) {
    std::ifstream in(trajectories[i]);
    std::vector<logio::TumLine> lines;
    if (!in || !logio::read_tum(&in, trajectories[i], &lines, &error)) continue;
    for (const logio::TumLine& l : lines) {
      const auto us = static_cast<uint64_t>(std::llround(l.t_s * 1e6));
      // A fresh restarted daemon's poses before the PLC re-seeded it are in no frame at all
      // (one on the saved map is in the map's frame from its first pose).
      if (i > 0 && !restart_on_map && (restart_ready_us == 0 || us < restart_ready_us)) {
        ++unscored_before_reseed;
        continue;
      }
      est.push_back({us, l.x, l.y, logio::tum_yaw_rad(l)});
      if (i > 0) est_after_restart.push_back(est.back());
      if (converged_us != 0 && us >= converged_us) est_converged.push_back(est.back());
      if (switch_done_us != 0 && us >= switch_done_us) est_after_switch.push_back(est.back());
    }
  }
  const std::vector<eval::PosePair> pairs = eval::pair_by_time(truth, est, 100000);
  const eval::TrajectoryScore ts = eval::score_trajectory(pairs);
  if (!temp_dir) {  // the truth next to the daemon's trajectories, same clock (TUM)
    std::vector<logio::TumPose> tp;
    tp.reserve(truth.size());
    for (const eval::TimedPose& p : truth) tp.push_back({p.stamp_us, p.x_m, p.y_m, p.theta_rad});
    (void)logio::write_tum_file(workdir + "/truth.tum", tp, 0,
                                "poleslam hil truth, CLOCK_MONOTONIC", &error);
  }
  const bool pose_scored = ts.count > 0;
  const eval::TrajectoryScore plc_score =
      eval::score_trajectory(eval::pair_by_time(truth, plc_poses, 100000));
  // The map the daemon saved at shutdown.
  std::vector<eval::TrueLandmark> truth_lm;
  for (const sim::Pole& p : world.poles) truth_lm.push_back({p.id, p.centre.x_m, p.centre.y_m});
  mapio::PoleMap saved;
  const bool map_loaded = mapio::load_map_file(map_path, &saved, &error) == mapio::LoadStatus::kOk;
  std::vector<eval::EstLandmark> est_lm;
  for (const mapio::MapPole& p : saved.poles) {
    est_lm.push_back({p.x_m, p.y_m, p.cov_xx_m2, p.cov_xy_m2, p.cov_yy_m2, p.id});
  }
  const eval::MapScore ms = eval::score_map(truth_lm, est_lm, nullptr);

  auto num = [](bool ok, double v) { return ok && std::isfinite(v) ? json(v) : json(nullptr); };
  json j;
  j["world"] = world.name;
  j["seed"] = seed;
  j["particles"] = fc.particles;
  j["mode"] = !start.map_file.empty()
                  ? json(start.global ? "localisation-global" : "localisation")
                  : json(settings::value_text(*estimator::find_setting("mode"), fc));
  j["backend"] = "cpu";
  j["faults"] = faults.names;
  j["speed"] = speed;
  j["sim_s"] = have_tick ? static_cast<double>(tick.stamp_us) * 1e-6 : 0.0;
  j["wall_s"] = static_cast<double>(wall_us) * 1e-6;
  j["pose_scored"] = pose_scored;
  j["scored_poses"] = ts.count;
  j["pose_rmse_m"] = num(pose_scored, ts.pose_rmse_m);
  j["pose_rmse_aligned_m"] = num(pose_scored, ts.pose_rmse_aligned_m);
  j["heading_rmse_rad"] = num(pose_scored, ts.heading_rmse_rad);
  j["max_error_m"] = num(pose_scored, ts.max_error_m);
  j["final_error_m"] = num(pose_scored, ts.final_error_m);
  j["plc_pose_rmse_m"] = num(plc_score.count > 0, plc_score.pose_rmse_m);
  j["map_scored"] = map_loaded;
  j["map_rmse_m"] = num(map_loaded, ms.map_rmse_m);
  j["landmarks_true"] = ms.landmarks_true;
  j["landmarks_estimated"] = ms.landmarks_estimated;
  j["landmarks_found"] = ms.landmarks_found;
  j["landmarks_spurious"] = ms.landmarks_spurious;
  j["latency_us"] = health.contains("latency_us") ? health["latency_us"] : json(nullptr);
  j["daemon_exited_on_its_own"] = daemon_died;
  j["daemon_clean_shutdown"] = clean;
  j["daemon_restarts"] = restarts;
  const eval::TrajectoryScore after =
      eval::score_trajectory(eval::pair_by_time(truth, est_after_restart, 100000));
  j["restart"] =
      restarts > 0
          ? json{{"mode", restart_on_map ? "localise on the map saved periodically before the "
                                           "kill, from the PLC's last pose"
                                         : "fresh (no map saved before the kill): the PLC "
                                           "re-seeds the pose over Modbus"},
                 {"map_poles", restart_map_poles},
                 {"frozen_ticks", frozen_ticks},
                 {"unscored_before_reseed", unscored_before_reseed},
                 {"scored_poses", after.count},
                 {"pose_rmse_m", num(after.count > 0, after.pose_rmse_m)},
                 {"max_error_m", num(after.count > 0, after.max_error_m)}}
          : json(nullptr);
  if (switch_at_s >= 0.0) {
    const eval::TrajectoryScore sw =
        eval::score_trajectory(eval::pair_by_time(truth, est_after_switch, 100000));
    j["switch"] = {{"at_s", switch_at_s},      {"save_result", switch_save_result},
                   {"result", switch_result},  {"done", switch_state == 3},
                   {"scored_poses", sw.count}, {"pose_rmse_m", num(sw.count > 0, sw.pose_rmse_m)}};
  }
  if (localised) {
    json l = health["filter"]["localisation"];
    const eval::TrajectoryScore conv =
        eval::score_trajectory(eval::pair_by_time(truth, est_converged, 100000));
    l["pose_rmse_after_converged_m"] = num(conv.count > 0, conv.pose_rmse_m);
    l["max_error_after_converged_m"] = num(conv.count > 0, conv.max_error_m);
    l["scored_after_converged"] = conv.count;
    j["localisation"] = l;
  }
  json bits = json::object();
  json flips = json::object();
  json seen = json::array();
  for (int b = 0; b < 16; ++b) {
    if (plc_bits[b] > 0) bits[kStatusNames[b]] = plc_bits[b];
    if (plc_flips[b] > 0) flips[kStatusNames[b]] = plc_flips[b];
    if ((plc_status_or >> b) & 1u) seen.push_back(kStatusNames[b]);
  }
  j["modbus_status"] = {{"reads", plc.reads},          {"failures", plc.failures},
                        {"tallied_after_s", kWarmupS}, {"tallied", plc_tallied},
                        {"bits_seen", seen},           {"reads_with_bit", bits},
                        {"transitions", flips}};
  j["counters"] = {{"hil",
                    {{"ticks", ticks},
                     {"late_ticks", late_ticks},
                     {"max_late_us", max_late_us},
                     {"scans", scans},
                     {"can_frames_sent", can_sent},
                     {"can_frames_dropped", can_dropped},
                     {"can_send_failures", can_send_failures},
                     {"gyro_frames_sent", gyro.frames()},
                     {"gyro_silent_ticks", gyro_silent_ticks},
                     {"lidar_scans_sent", lidar.stats.scans_sent.load()},
                     {"lidar_connections", proxy.stats.connections.load()},
                     {"lidar_refused", proxy.stats.refused.load()},
                     {"lidar_unplugs", proxy.stats.unplugs.load()},
                     {"lidar_bytes", proxy.stats.bytes_down.load()},
                     {"lidar_bytes_corrupted", proxy.stats.bytes_corrupted.load()},
                     {"lidar_corruption_bursts", proxy.stats.bursts.load()},
                     {"lidar_scan_telegrams", proxy.stats.scan_telegrams.load()},
                     {"lidar_scan_telegrams_intact", proxy.stats.scan_telegrams_intact.load()}}},
                   {"daemon", health}};
  j["workdir"] = temp_dir ? json(nullptr) : json(workdir);

  std::printf("hil: world %s, %s, %.1f s simulated in %.1f s, faults: %s\n",
              world.name.empty() ? "built-in" : world.name.c_str(),
              (std::to_string(fc.particles) + " particles").c_str(), j["sim_s"].get<double>(),
              j["wall_s"].get<double>(), faults.names.empty() ? "none" : faults_spec.c_str());
  if (pose_scored) {
    std::printf("pose RMSE %.4f m (aligned %.4f), max %.4f m, heading RMSE %.4f rad, %lld poses\n",
                ts.pose_rmse_m, ts.pose_rmse_aligned_m, ts.max_error_m, ts.heading_rmse_rad,
                static_cast<long long>(ts.count));
  } else {
    std::printf("pose NOT SCORED: the daemon published no pose within the truth's time span\n");
  }
  if (health.contains("latency_us")) {
    std::printf("latency scan->published: p50 %s us, p99 %s us, max %s us\n",
                health["latency_us"]["p50"].dump().c_str(),
                health["latency_us"]["p99"].dump().c_str(),
                health["latency_us"]["max"].dump().c_str());
  }
  std::printf("modbus status bits seen: %s\n", seen.dump().c_str());
  if (restarts > 0 && after.count > 0) {
    std::printf("after the restart (%s): pose RMSE %.4f m, max %.4f m, %lld poses\n",
                restart_on_map ? "on the saved map" : "fresh", after.pose_rmse_m, after.max_error_m,
                static_cast<long long>(after.count));
  }
  if (localised) {
    const json& l = j["localisation"];
    std::printf("localisation on %s poles: converged %s, time to converge %s s\n",
                l["map_poles"].dump().c_str(), l["ever_converged"].dump().c_str(),
                l["time_to_converge_s"].dump().c_str());
  }
  if (daemon_died)
    std::fprintf(stderr, "poleslam hil: the daemon exited on its own (log: %s)\n",
                 log_path.c_str());
  if (json_out) std::printf("%s\n", j.dump().c_str());
  if (temp_dir) {
    for (const std::string& t : trajectories) (void)::unlink(t.c_str());
    for (const std::string& f :
         {config_path, map_path, log_path, workdir + "/poleslamd.restart.yaml",
          workdir + "/site.restart.map"}) {
      (void)::unlink(f.c_str());
    }
    (void)::rmdir(workdir.c_str());
  }
  if (daemon_died) return kExitFailure;
  return pose_scored ? kExitOk : kExitUnscored;
}

CommandRegistrar reg(kCmd, "hardware-in-the-loop: simulator, emulated devices and poleslamd",
                     &run_hil);

}  // namespace
}  // namespace poleslam::cli
