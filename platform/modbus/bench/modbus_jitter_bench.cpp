// modbus_jitter_bench: does serving Modbus clients disturb the estimator's publish loop?
//
// A publisher thread publishes a PoseSnapshot every 1/rate_hz seconds (absolute deadlines with
// clock_nanosleep), as the estimator loop does; N client threads connect to the server with
// libmodbus, read the whole input-register block a few times, check the test pattern, and
// disconnect, over and over. Printed: the publish period jitter (|period - nominal|: max, p99,
// mean), the cost of publish() itself, and the client / server counters.
//
//   modbus_jitter_bench [--clients 50] [--duration-s 10] [--rate-hz 100] [--reads 5]
//                       [--client-pause-ms 0] [--fifo] [--pin] [--json]
// --client-pause-ms: sleep between a client's requests and reconnects (0 = as fast as it can,
//   a stress test; 20 is a PLC polling at 50 Hz).
// --fifo: SCHED_FIFO for the publisher (needs CAP_SYS_NICE; reported if refused).
// --ab: alternate 1 s with the clients idle (disconnected) and 1 s with them active, and report
//   both sets: background load on a shared machine then hits both alike, so the difference is
//   what the Modbus traffic costs the publisher.
// --pin: publisher on CPU 0, server and clients on the other CPUs (an estimator core, as on the
//   robot; the clients of a real deployment are not even on the same machine).
// Also printed: the hypervisor's steal time during the run (/proc/stat), which no code here can
// prevent: a VM whose vCPU is descheduled misses its deadlines whatever it runs.
#include <modbus/modbus.h>
#include <pthread.h>
#include <sched.h>
#include <sys/sysinfo.h>
#include <time.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "modbus_server/pose_server.hpp"

namespace pm = poleslam::platform::modbus;

namespace {

int64_t now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

struct ClientCounts {
  std::atomic<uint64_t> connects{0}, connect_failures{0}, reads{0}, read_failures{0},
      pattern_mismatches{0};
};

// Sum of the "steal" column over all CPUs, in clock ticks (0 when unavailable).
uint64_t steal_ticks() {
  std::ifstream f("/proc/stat");
  std::string line;
  if (!std::getline(f, line)) return 0;
  std::istringstream in(line);
  std::string cpu;
  uint64_t v[8] = {};
  in >> cpu;
  for (auto& x : v) in >> x;
  return v[7];
}

bool pin_to(int first_cpu, int last_cpu) {
  cpu_set_t set;
  CPU_ZERO(&set);
  for (int c = first_cpu; c <= last_cpu; ++c) CPU_SET(c, &set);
  return pthread_setaffinity_np(pthread_self(), sizeof(set), &set) == 0;
}

void client_loop(uint16_t port, int max_reads, int pause_ms, unsigned seed,
                 const std::atomic<bool>& stop, const std::atomic<bool>& active,
                 ClientCounts* counts) {
  const auto pause = std::chrono::milliseconds(pause_ms);
  uint16_t regs[pm::ir::kCount];
  unsigned state = seed;
  while (!stop.load(std::memory_order_relaxed)) {
    if (!active.load(std::memory_order_relaxed)) {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
      continue;
    }
    modbus_t* ctx = modbus_new_tcp("127.0.0.1", port);
    if (ctx == nullptr) {
      counts->connect_failures.fetch_add(1);
      continue;
    }
    modbus_set_response_timeout(ctx, 1, 0);
    if (modbus_connect(ctx) != 0) {
      counts->connect_failures.fetch_add(1);
      modbus_free(ctx);
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
      continue;
    }
    counts->connects.fetch_add(1);
    state = state * 1103515245u + 12345u;
    const int reads = 1 + static_cast<int>((state >> 16) % static_cast<unsigned>(max_reads));
    for (int r = 0; r < reads && !stop.load(std::memory_order_relaxed) &&
                    active.load(std::memory_order_relaxed);
         ++r) {
      if (modbus_read_input_registers(ctx, 0, pm::ir::kCount, regs) != pm::ir::kCount) {
        counts->read_failures.fetch_add(1);
        break;
      }
      counts->reads.fetch_add(1);
      if (pm::unpack_f32(regs + pm::ir::kTestPatternF32, pm::WordOrder::kABCD) !=
          pm::kTestPatternF32) {
        counts->pattern_mismatches.fetch_add(1);
      }
      if (pause_ms > 0) std::this_thread::sleep_for(pause);
    }
    modbus_close(ctx);
    modbus_free(ctx);
    if (pause_ms > 0) std::this_thread::sleep_for(pause);
  }
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const size_t idx = static_cast<size_t>(std::ceil(p * static_cast<double>(v.size()))) - 1;
  return v[std::min(idx, v.size() - 1)];
}

struct Summary {
  size_t n = 0;
  double max = 0.0, p99 = 0.0, mean = 0.0;
};

Summary summarize(const std::vector<double>& v) {
  Summary s;
  s.n = v.size();
  if (v.empty()) return s;
  for (double d : v) s.mean += d;
  s.mean /= static_cast<double>(v.size());
  s.max = *std::max_element(v.begin(), v.end());
  s.p99 = percentile(v, 0.99);
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  int clients = 50;
  double duration_s = 10.0;
  double rate_hz = 100.0;
  int max_reads = 5;
  int pause_ms = 0;
  bool fifo = false;
  bool pin = false;
  bool ab = false;
  bool json = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&](double* v) {
      if (i + 1 >= argc) return false;
      char* end = nullptr;
      *v = std::strtod(argv[++i], &end);
      return end != nullptr && *end == '\0';
    };
    double v = 0.0;
    if (a == "--clients" && next(&v) && v >= 0 && v <= 500) {
      clients = static_cast<int>(v);
    } else if (a == "--duration-s" && next(&v) && v > 0) {
      duration_s = v;
    } else if (a == "--rate-hz" && next(&v) && v > 0 && v <= 10000) {
      rate_hz = v;
    } else if (a == "--reads" && next(&v) && v >= 1) {
      max_reads = static_cast<int>(v);
    } else if (a == "--client-pause-ms" && next(&v) && v >= 0 && v <= 10000) {
      pause_ms = static_cast<int>(v);
    } else if (a == "--ab") {
      ab = true;
    } else if (a == "--pin") {
      pin = true;
    } else if (a == "--fifo") {
      fifo = true;
    } else if (a == "--json") {
      json = true;
    } else {
      std::fprintf(stderr,
                   "usage: modbus_jitter_bench [--clients N] [--duration-s S] [--rate-hz R] "
                   "[--reads K] [--client-pause-ms MS] [--ab] [--fifo] [--pin] [--json]\n"
                   "(bad or unknown option '%s')\n",
                   a.c_str());
      return 2;
    }
  }

  const int ncpu = get_nprocs();
  std::string pin_note = "not requested";
  if (pin) {
    // Threads inherit the creator's affinity: server and clients get CPUs 1.., the publisher
    // moves itself to CPU 0 below.
    if (ncpu < 2) {
      pin_note = "refused: one CPU";
      pin = false;
    } else {
      pin_note = pin_to(1, ncpu - 1) ? "publisher CPU 0, rest CPUs 1-" + std::to_string(ncpu - 1)
                                     : "refused: pthread_setaffinity_np failed";
    }
  }
  pm::PoseServer server;
  pm::ServerConfig cfg;
  cfg.bind_address = "127.0.0.1";
  cfg.port = 0;
  cfg.max_clients = std::max(64, 2 * clients + 8);  // a closing client may still hold a slot
  std::string error;
  if (server.start(cfg, &error) != poleslam::hal::Status::kOk) {
    std::fprintf(stderr, "modbus_jitter_bench: cannot start server: %s\n", error.c_str());
    return 1;
  }
  const uint16_t port = server.port();

  std::atomic<bool> stop{false};
  std::atomic<bool> active{!ab};
  ClientCounts counts;
  std::vector<std::thread> client_threads;
  for (int c = 0; c < clients; ++c) {
    client_threads.emplace_back(client_loop, port, max_reads, pause_ms,
                                1234u + static_cast<unsigned>(c), std::cref(stop),
                                std::cref(active), &counts);
  }

  const int64_t period_ns = static_cast<int64_t>(1e9 / rate_hz);
  const size_t n_periods = static_cast<size_t>(duration_s * rate_hz);
  const size_t phase_periods = static_cast<size_t>(rate_hz);  // 1 s phases with --ab
  std::vector<double> dev_us, publish_us, idle_dev_us;        // idle_dev_us: --ab idle phases
  dev_us.reserve(n_periods);
  publish_us.reserve(n_periods);
  idle_dev_us.reserve(n_periods);
  std::string fifo_note = "not requested";
  const uint64_t steal0 = steal_ticks();
  std::thread publisher([&] {
    if (pin && !pin_to(0, 0)) pin_note = "refused for the publisher";
    if (fifo) {
      sched_param sp{};
      sp.sched_priority = 50;
      const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
      fifo_note = rc == 0 ? "SCHED_FIFO 50" : std::string("refused: ") + std::strerror(rc);
    }
    pm::PoseSnapshot snap;
    snap.mode = pm::FilterMode::kSlam;
    snap.status_bits = pm::status_bits::kPoseValid | pm::status_bits::kFilterOk;
    int64_t deadline = now_ns() + period_ns;
    int64_t prev = -1;
    for (size_t k = 0; k <= n_periods; ++k) {
      // --ab: even seconds idle, odd seconds active (the first period of a phase is measured
      // against the last one of the previous phase and counted in the new phase).
      const bool phase_active = !ab || ((k / phase_periods) % 2 == 1);
      if (ab) active.store(phase_active, std::memory_order_relaxed);
      timespec ts{};
      ts.tv_sec = static_cast<time_t>(deadline / 1000000000LL);
      ts.tv_nsec = static_cast<long>(deadline % 1000000000LL);
      while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
      }
      const int64_t t = now_ns();
      snap.stamp_us = static_cast<uint64_t>(t / 1000);
      snap.x_m = 0.001 * static_cast<double>(k);
      snap.theta_rad = std::sin(0.01 * static_cast<double>(k));
      server.publish(snap);
      const int64_t t_after = now_ns();
      pm::Command cmd;
      while (server.poll_command(&cmd)) {
      }
      if (prev >= 0) {
        const double dev = std::fabs(static_cast<double>(t - prev - period_ns)) / 1000.0;
        (phase_active ? dev_us : idle_dev_us).push_back(dev);
        publish_us.push_back(static_cast<double>(t_after - t) / 1000.0);
      }
      prev = t;
      deadline += period_ns;
    }
  });
  publisher.join();
  const uint64_t steal1 = steal_ticks();
  stop.store(true);
  for (auto& t : client_threads) t.join();
  const pm::ServerStats st = server.stats();
  server.stop();

  const Summary act = summarize(dev_us);
  const Summary idle = summarize(idle_dev_us);
  const double mean = act.mean, max_dev = act.max, p99 = act.p99;
  const double pub_max =
      publish_us.empty() ? 0.0 : *std::max_element(publish_us.begin(), publish_us.end());
  const double pub_p99 = percentile(publish_us, 0.99);
  const unsigned hw = std::thread::hardware_concurrency();

  const double steal_ms =
      static_cast<double>(steal1 - steal0) * 1000.0 / static_cast<double>(sysconf(_SC_CLK_TCK));
  std::printf(
      "modbus_jitter_bench: %d clients (pause %d ms), %.1f s at %.1f Hz, %u hardware "
      "threads, scheduling: %s, pinning: %s\n",
      clients, pause_ms, duration_s, rate_hz, hw, fifo_note.c_str(), pin_note.c_str());
  std::printf("hypervisor steal time during the run: %.0f ms (all CPUs)\n", steal_ms);
  std::printf(
      "publish period jitter, clients active, |period - %.3f ms| over %zu periods: max %.1f us, "
      "p99 %.1f us, "
      "mean %.1f us  (target: max < 1000 us) -> %s\n",
      static_cast<double>(period_ns) / 1e6, dev_us.size(), max_dev, p99, mean,
      max_dev < 1000.0 ? "PASS" : "FAIL");
  if (ab) {
    std::printf(
        "  same run, clients idle (disconnected) phases, %zu periods: max %.1f us, "
        "p99 %.1f us, mean %.1f us\n",
        idle.n, idle.max, idle.p99, idle.mean);
  }
  std::printf("publish() call: max %.2f us, p99 %.2f us\n", pub_max, pub_p99);
  std::printf(
      "clients: %llu connects (%llu failed), %llu reads (%llu failed), %llu test-pattern "
      "mismatches\n",
      static_cast<unsigned long long>(counts.connects.load()),
      static_cast<unsigned long long>(counts.connect_failures.load()),
      static_cast<unsigned long long>(counts.reads.load()),
      static_cast<unsigned long long>(counts.read_failures.load()),
      static_cast<unsigned long long>(counts.pattern_mismatches.load()));
  std::printf(
      "server: %llu accepted, %llu rejected, %llu closed, %llu requests, %llu replies, "
      "%llu exceptions, dropped %llu (header) %llu (mid-request) %llu (timeout) %llu (io), "
      "%llu publishes\n",
      static_cast<unsigned long long>(st.connections_accepted),
      static_cast<unsigned long long>(st.connections_rejected),
      static_cast<unsigned long long>(st.clients_closed),
      static_cast<unsigned long long>(st.requests), static_cast<unsigned long long>(st.replies),
      static_cast<unsigned long long>(st.exceptions),
      static_cast<unsigned long long>(st.dropped_bad_header),
      static_cast<unsigned long long>(st.dropped_mid_request),
      static_cast<unsigned long long>(st.dropped_timeout),
      static_cast<unsigned long long>(st.dropped_io_error),
      static_cast<unsigned long long>(st.publishes));
  if (json) {
    std::printf(
        "{\"clients\":%d,\"duration_s\":%.3f,\"rate_hz\":%.3f,\"periods\":%zu,"
        "\"jitter_max_us\":%.2f,\"jitter_p99_us\":%.2f,\"jitter_mean_us\":%.2f,"
        "\"publish_max_us\":%.3f,\"publish_p99_us\":%.3f,\"connects\":%llu,"
        "\"reads\":%llu,\"read_failures\":%llu,\"pattern_mismatches\":%llu,"
        "\"server_accepted\":%llu,\"server_requests\":%llu,\"steal_ms\":%.0f,"
        "\"idle_jitter_max_us\":%.2f,\"idle_jitter_p99_us\":%.2f}\n",
        clients, duration_s, rate_hz, dev_us.size(), max_dev, p99, mean, pub_max, pub_p99,
        static_cast<unsigned long long>(counts.connects.load()),
        static_cast<unsigned long long>(counts.reads.load()),
        static_cast<unsigned long long>(counts.read_failures.load()),
        static_cast<unsigned long long>(counts.pattern_mismatches.load()),
        static_cast<unsigned long long>(st.connections_accepted),
        static_cast<unsigned long long>(st.requests), steal_ms, idle.max, idle.p99);
  }
  return 0;
}
