// poleslamd: the robot daemon (docs/daemon.md). A composition root: configuration, devices,
// filter, Modbus server and signals; the loop is daemon.cpp.
#include <signal.h>

#include <cstdio>
#include <cstring>
#include <string>

#include "daemon/config.hpp"
#include "daemon/daemon.hpp"

namespace {

poleslam::daemon::Signals g_signals;

extern "C" void on_stop(int) {
  g_signals.stop.store(true);
}
extern "C" void on_usr1(int) {
  g_signals.save_map.store(true);
}

constexpr const char* kUsage =
    "usage: poleslamd --config FILE.yaml [--trajectory FILE.tum] [--check]\n"
    "  --config FILE      the daemon's configuration (docs/daemon.md)\n"
    "  --trajectory FILE  write every published pose in TUM format (overrides logging.trajectory)\n"
    "  --check            read and check the configuration, then exit (0: valid)\n"
    "signals: SIGINT/SIGTERM shut down (map saved); SIGUSR1 saves the map.\n"
    "exit codes: 0 ok; 1 start-up failure (backend, port, files); 2 bad option or configuration\n";

}  // namespace

int main(int argc, char** argv) {
  std::string config_path, trajectory;
  bool check = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if ((a == "--config" || a == "--trajectory") && i + 1 < argc) {
      (a == "--config" ? config_path : trajectory) = argv[++i];
    } else if (a == "--check") {
      check = true;
    } else if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    } else {
      std::fprintf(stderr, "poleslamd: unknown or incomplete option '%s'\n%s", a.c_str(), kUsage);
      return 2;
    }
  }
  if (config_path.empty()) {
    std::fprintf(stderr, "poleslamd: --config FILE is required\n%s", kUsage);
    return 2;
  }
  poleslam::daemon::DaemonConfig cfg;
  std::string error;
  if (!poleslam::daemon::load_config(config_path, &cfg, &error)) {
    std::fprintf(stderr, "poleslamd: %s\n", error.c_str());
    return 2;
  }
  if (!trajectory.empty()) cfg.trajectory = trajectory;
  if (check) {
    std::printf("poleslamd: %s: configuration ok\n", config_path.c_str());
    return 0;
  }

  struct sigaction sa {};
  sigemptyset(&sa.sa_mask);
  sa.sa_handler = on_stop;
  struct sigaction su {};
  sigemptyset(&su.sa_mask);
  su.sa_handler = on_usr1;
  struct sigaction ign {};
  sigemptyset(&ign.sa_mask);
  ign.sa_handler = SIG_IGN;
  if (sigaction(SIGINT, &sa, nullptr) != 0 || sigaction(SIGTERM, &sa, nullptr) != 0 ||
      sigaction(SIGUSR1, &su, nullptr) != 0 || sigaction(SIGPIPE, &ign, nullptr) != 0) {
    std::fprintf(stderr, "poleslamd: sigaction: %s\n", std::strerror(errno));
    return 1;
  }

  poleslam::daemon::Daemon d(cfg);
  if (!d.init(&error)) {
    std::fprintf(stderr, "poleslamd: %s\n", error.c_str());
    return 1;
  }
  return d.run(g_signals);
}
