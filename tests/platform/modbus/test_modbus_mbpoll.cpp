// The pose server read and written by Debian's mbpoll, a Modbus master none of us wrote.
// Skipped (exit 77) when mbpoll is not installed. Every mbpoll run is bounded: its own -o 1
// response timeout, and a watchdog that kills it after 10 s.
#include <doctest/doctest.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "modbus_test_util.hpp"
#include "test_support.hpp"

extern char** environ;

namespace pm = poleslam::platform::modbus;
using poleslam::hal::Status;
using namespace poleslam::test::modbus;

namespace {

std::string find_mbpoll() {
  const char* path = std::getenv("PATH");
  std::string dirs = path != nullptr ? path : "/usr/bin:/bin";
  dirs += ":/usr/bin:/usr/local/bin";
  std::stringstream ss(dirs);
  std::string dir;
  while (std::getline(ss, dir, ':')) {
    if (dir.empty()) continue;
    const std::string p = dir + "/mbpoll";
    if (::access(p.c_str(), X_OK) == 0) return p;
  }
  return "";
}

struct RunResult {
  int exit_code = -1;  // -1: killed by the watchdog or could not start
  std::string output;  // stdout and stderr
};

RunResult run_mbpoll(const std::string& exe, const std::vector<std::string>& args) {
  RunResult res;
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) return res;
  poleslam::platform::UniqueFd rd(fds[0]), wr(fds[1]);
  posix_spawn_file_actions_t fa;
  if (posix_spawn_file_actions_init(&fa) != 0) return res;
  posix_spawn_file_actions_adddup2(&fa, wr.get(), 1);
  posix_spawn_file_actions_adddup2(&fa, wr.get(), 2);
  std::vector<std::string> all = {exe};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, exe.c_str(), &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  wr.reset();
  if (rc != 0) return res;
  const int64_t end = now_ms() + 10000;
  bool killed = false;
  for (;;) {
    const int64_t left = end - now_ms();
    if (left <= 0) {
      ::kill(pid, SIGKILL);
      killed = true;
      break;
    }
    pollfd p{rd.get(), POLLIN, 0};
    const int prc = ::poll(&p, 1, static_cast<int>(left));
    if (prc < 0 && errno == EINTR) continue;
    if (prc <= 0) continue;
    char buf[1024];
    const ssize_t n = ::read(rd.get(), buf, sizeof(buf));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;  // EOF: mbpoll exited (or closed its output)
    res.output.append(buf, static_cast<size_t>(n));
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (!killed && WIFEXITED(status)) res.exit_code = WEXITSTATUS(status);
  return res;
}

/// mbpoll prints one "[ref]: \tvalue" line per value; returns the text after the colon.
std::string value_at(const std::string& out, int ref) {
  const std::string key = "[" + std::to_string(ref) + "]:";
  const size_t at = out.find(key);
  if (at == std::string::npos) return "";
  size_t b = at + key.size();
  while (b < out.size() && (out[b] == ' ' || out[b] == '\t')) ++b;
  size_t e = b;
  while (e < out.size() && out[e] != '\n' && out[e] != '\r') ++e;
  return out.substr(b, e - b);
}

double value_num(const std::string& out, int ref) {
  const std::string v = value_at(out, ref);
  if (v.empty()) return std::nan("");
  char* end = nullptr;
  const double d = std::strtod(v.c_str(), &end);
  return end == v.c_str() ? std::nan("") : d;
}

std::vector<std::string> base_args(uint16_t port) {
  return {"-m", "tcp", "-p", std::to_string(port), "-0", "-1", "-q", "-o", "1"};
}

}  // namespace

TEST_CASE("mbpoll reads the test pattern and a published pose") {
  const std::string exe = find_mbpoll();
  if (exe.empty()) {
    poleslam::test::request_skip("mbpoll not installed (apt install mbpoll)");
    return;
  }
  pm::PoseServer server;
  std::string err;
  REQUIRE_MESSAGE(server.start(local_config(), &err) == Status::kOk, err);
  pm::PoseSnapshot s;
  s.x_m = 12.5;
  s.y_m = -7.25;
  s.theta_rad = 1.5;
  s.landmark_count = 11;
  s.mode = pm::FilterMode::kSlam;
  server.publish(s);
  const uint16_t port = server.port();

  SUBCASE("test pattern as float, ABCD (-B)") {
    auto args = base_args(port);
    args.insert(args.end(), {"-r", "0", "-c", "1", "-t", "3:float", "-B", "127.0.0.1"});
    const RunResult r = run_mbpoll(exe, args);
    INFO(r.output);
    CHECK(r.exit_code == 0);
    CHECK(value_num(r.output, 0) == 123456.0);
  }
  SUBCASE("pose x, y, theta as floats") {
    auto args = base_args(port);
    args.insert(args.end(), {"-r", std::to_string(pm::ir::kXF32), "-c", "3", "-t", "3:float", "-B",
                             "127.0.0.1"});
    const RunResult r = run_mbpoll(exe, args);
    INFO(r.output);
    CHECK(r.exit_code == 0);
    CHECK(value_num(r.output, pm::ir::kXF32) == 12.5);
    CHECK(value_num(r.output, pm::ir::kYF32) == -7.25);
    CHECK(value_num(r.output, pm::ir::kThetaF32) == 1.5);
  }
  SUBCASE("pose as int32 mm / mrad") {
    auto args = base_args(port);
    args.insert(args.end(),
                {"-r", std::to_string(pm::ir::kXMm), "-c", "3", "-t", "3:int", "-B", "127.0.0.1"});
    const RunResult r = run_mbpoll(exe, args);
    INFO(r.output);
    CHECK(r.exit_code == 0);
    CHECK(value_num(r.output, pm::ir::kXMm) == 12500);
    CHECK(value_num(r.output, pm::ir::kYMm) == -7250);
    CHECK(value_num(r.output, pm::ir::kThetaMrad) == 1500);
  }
  SUBCASE("16-bit registers: version, mode, landmark count") {
    auto args = base_args(port);
    args.insert(args.end(),
                {"-r", "0", "-c", std::to_string(pm::ir::kCount), "-t", "3", "127.0.0.1"});
    const RunResult r = run_mbpoll(exe, args);
    INFO(r.output);
    CHECK(r.exit_code == 0);
    CHECK(value_num(r.output, pm::ir::kMapVersion) == 1);
    CHECK(value_num(r.output, pm::ir::kMode) == 1);
    CHECK(value_num(r.output, pm::ir::kLandmarkCount) == 11);
    CHECK(value_num(r.output, pm::ir::kHeartbeat) == 1);
  }
  SUBCASE("without -B mbpoll expects CDAB, so ABCD data reads wrong: the check works") {
    auto args = base_args(port);
    args.insert(args.end(), {"-r", "0", "-c", "1", "-t", "3:float", "127.0.0.1"});
    const RunResult r = run_mbpoll(exe, args);
    INFO(r.output);
    CHECK(r.exit_code == 0);
    CHECK(value_num(r.output, 0) != 123456.0);
  }
  SUBCASE("out-of-range read is refused with an exception, server still serves") {
    auto args = base_args(port);
    args.insert(args.end(),
                {"-r", std::to_string(pm::ir::kCount), "-c", "1", "-t", "3", "127.0.0.1"});
    const RunResult r = run_mbpoll(exe, args);
    INFO(r.output);
    CHECK(r.output.find("Illegal data address") != std::string::npos);
    CHECK(value_at(r.output, pm::ir::kCount).empty());
    CHECK(server.stats().exceptions == 1);
    auto ok = base_args(port);
    ok.insert(ok.end(), {"-r", "0", "-c", "1", "-t", "3:float", "-B", "127.0.0.1"});
    CHECK(value_num(run_mbpoll(exe, ok).output, 0) == 123456.0);
  }
  SUBCASE("writing the command register queues a command") {
    auto args = base_args(port);
    args.insert(args.end(), {"-r", "0", "-t", "4", "127.0.0.1", "2"});
    const RunResult r = run_mbpoll(exe, args);
    INFO(r.output);
    CHECK(r.exit_code == 0);
    pm::Command cmd;
    REQUIRE(server.poll_command(&cmd));
    CHECK(cmd.code == pm::CommandCode::kSaveMap);
    auto bad = base_args(port);
    bad.insert(bad.end(), {"-r", "0", "-t", "4", "127.0.0.1", "1234"});
    const RunResult rb = run_mbpoll(exe, bad);
    INFO(rb.output);
    CHECK(rb.output.find("Illegal data value") != std::string::npos);
    CHECK_FALSE(server.poll_command(&cmd));
  }
  server.stop();
}

TEST_CASE("mbpoll with a CDAB-configured server reads the pattern without -B") {
  const std::string exe = find_mbpoll();
  if (exe.empty()) {
    poleslam::test::request_skip("mbpoll not installed (apt install mbpoll)");
    return;
  }
  pm::PoseServer server;
  pm::ServerConfig cfg = local_config();
  cfg.word_order = pm::WordOrder::kCDAB;
  std::string err;
  REQUIRE_MESSAGE(server.start(cfg, &err) == Status::kOk, err);
  pm::PoseSnapshot s;
  s.x_m = -0.5;
  server.publish(s);
  auto args = base_args(server.port());
  args.insert(args.end(), {"-r", "0", "-c", "1", "-t", "3:float", "127.0.0.1"});
  RunResult r = run_mbpoll(exe, args);
  INFO(r.output);
  CHECK(r.exit_code == 0);
  CHECK(value_num(r.output, 0) == 123456.0);
  args = base_args(server.port());
  args.insert(args.end(),
              {"-r", std::to_string(pm::ir::kXF32), "-c", "1", "-t", "3:float", "127.0.0.1"});
  r = run_mbpoll(exe, args);
  CHECK(value_num(r.output, pm::ir::kXF32) == -0.5);
  server.stop();
}
