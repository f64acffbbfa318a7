// End to end: `poleslam modbus-serve --port 0` (simulated robot + filter) read and commanded
// by a libmodbus client over 127.0.0.1. Each child process is bounded (--duration and a
// watchdog that kills it); the port is the one the command prints.
#include <doctest/doctest.h>
#include <fcntl.h>
#include <modbus/modbus.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <cmath>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "modbus_test_util.hpp"

extern char** environ;

namespace pm = poleslam::platform::modbus;
using namespace poleslam::test::modbus;

namespace {

// A child process with its stdout+stderr on a pipe; killed on destruction if still running.
class Child {
 public:
  explicit Child(std::vector<std::string> args) {
    int fds[2];
    if (::pipe2(fds, O_CLOEXEC) != 0) return;
    poleslam::platform::UniqueFd rd(fds[0]), wr(fds[1]);
    posix_spawn_file_actions_t fa;
    if (posix_spawn_file_actions_init(&fa) != 0) return;
    posix_spawn_file_actions_adddup2(&fa, wr.get(), 1);
    posix_spawn_file_actions_adddup2(&fa, wr.get(), 2);
    args.insert(args.begin(), POLESLAM_CLI_PATH);
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    const int rc = posix_spawn(&pid_, POLESLAM_CLI_PATH, &fa, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0) pid_ = -1;
    out_ = std::move(rd);
  }
  ~Child() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      int st = 0;
      while (::waitpid(pid_, &st, 0) < 0 && errno == EINTR) {
      }
    }
  }
  bool started() const { return pid_ > 0; }

  /// Reads output until `needle` appears or `timeout_ms` passes. @return found.
  bool wait_for(const std::string& needle, int timeout_ms) {
    const int64_t end = now_ms() + timeout_ms;
    while (text_.find(needle) == std::string::npos) {
      const int64_t left = end - now_ms();
      if (left <= 0 || !read_some(static_cast<int>(left))) return false;
    }
    return true;
  }

  /// Sends `sig` (0: none) and waits up to `timeout_ms` for the exit; drains the output.
  /// @return the exit code, or -1 when it had to be killed / died by a signal.
  int finish(int sig, int timeout_ms) {
    if (pid_ <= 0) return -1;
    if (sig != 0) ::kill(pid_, sig);
    const int64_t end = now_ms() + timeout_ms;
    while (now_ms() < end && read_some(static_cast<int>(end - now_ms()))) {
    }
    int st = 0;
    pid_t r = 0;
    while (now_ms() < end && (r = ::waitpid(pid_, &st, WNOHANG)) == 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    if (r != pid_) {
      ::kill(pid_, SIGKILL);
      while (::waitpid(pid_, &st, 0) < 0 && errno == EINTR) {
      }
      pid_ = -1;
      return -1;
    }
    pid_ = -1;
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  }

  const std::string& text() const { return text_; }

 private:
  // @return false on EOF or timeout.
  bool read_some(int timeout_ms) {
    pollfd p{out_.get(), POLLIN, 0};
    const int rc = ::poll(&p, 1, timeout_ms);
    if (rc <= 0) return rc < 0 && errno == EINTR;
    char buf[4096];
    const ssize_t n = ::read(out_.get(), buf, sizeof(buf));
    if (n < 0) return errno == EINTR;
    if (n == 0) return false;
    text_.append(buf, static_cast<size_t>(n));
    return true;
  }

  pid_t pid_ = -1;
  poleslam::platform::UniqueFd out_;
  std::string text_;
};

uint16_t printed_port(const std::string& text) {
  const std::string key = "listening on 127.0.0.1:";
  const size_t at = text.find(key);
  if (at == std::string::npos) return 0;
  return static_cast<uint16_t>(std::strtoul(text.c_str() + at + key.size(), nullptr, 10));
}

struct ModbusDeleter {
  void operator()(modbus_t* ctx) const {
    modbus_close(ctx);
    modbus_free(ctx);
  }
};

std::string last_line(const std::string& text) {
  size_t end = text.find_last_not_of("\r\n");
  if (end == std::string::npos) return "";
  const size_t begin = text.rfind('\n', end);
  return text.substr(begin == std::string::npos ? 0 : begin + 1,
                     end - (begin == std::string::npos ? 0 : begin + 1) + 1);
}

}  // namespace

TEST_CASE("modbus-serve publishes the simulated robot and runs commands") {
  Child child({"modbus-serve", "--port", "0", "--particles", "100", "--duration", "60", "--quiet",
               "--json"});
  REQUIRE(child.started());
  REQUIRE_MESSAGE(child.wait_for("(expect 123456)", 20000), child.text());
  const uint16_t port = printed_port(child.text());
  REQUIRE(port != 0);

  std::unique_ptr<modbus_t, ModbusDeleter> c(modbus_new_tcp("127.0.0.1", port));
  REQUIRE(c != nullptr);
  REQUIRE(modbus_set_response_timeout(c.get(), 2, 0) == 0);
  REQUIRE(modbus_connect(c.get()) == 0);
  uint16_t a[pm::ir::kCount], b[pm::ir::kCount];
  REQUIRE(modbus_read_input_registers(c.get(), 0, pm::ir::kCount, a) == pm::ir::kCount);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  REQUIRE(modbus_read_input_registers(c.get(), 0, pm::ir::kCount, b) == pm::ir::kCount);
  const auto o = pm::WordOrder::kABCD;
  CHECK(pm::unpack_f32(&b[pm::ir::kTestPatternF32], o) == 123456.0f);
  // 100 Hz publishing: ~50 heartbeats in 0.5 s (loose bounds: shared CI machines stall).
  const uint16_t beats = static_cast<uint16_t>(b[pm::ir::kHeartbeat] - a[pm::ir::kHeartbeat]);
  CHECK(beats >= 10);
  CHECK(beats <= 100);
  CHECK((b[pm::ir::kStatus] & pm::status_bits::kSimulated) != 0);
  CHECK((b[pm::ir::kStatus] & pm::status_bits::kPoseValid) != 0);
  CHECK((b[pm::ir::kStatus] & pm::status_bits::kStale) == 0);
  CHECK(b[pm::ir::kMode] == static_cast<uint16_t>(pm::FilterMode::kSlam));
  CHECK(pm::unpack_f32(&b[pm::ir::kNeff], o) > 0.0f);
  CHECK(pm::unpack_u32(&b[pm::ir::kStampMs], o) > pm::unpack_u32(&a[pm::ir::kStampMs], o));
  // The robot drives: the pose moves between the two reads; float and mm registers agree.
  const float ax = pm::unpack_f32(&a[pm::ir::kXF32], o), ay = pm::unpack_f32(&a[pm::ir::kYF32], o);
  const float bx = pm::unpack_f32(&b[pm::ir::kXF32], o), by = pm::unpack_f32(&b[pm::ir::kYF32], o);
  CHECK(std::hypot(bx - ax, by - ay) > 0.02f);
  CHECK(std::abs(pm::unpack_i32(&b[pm::ir::kXMm], o) - std::lround(bx * 1000.0f)) <= 1);

  // Reset at a pose far from the path: the published pose jumps there.
  uint16_t hr[pm::hr::kCount];
  hr[pm::hr::kCommand] = static_cast<uint16_t>(pm::CommandCode::kResetAtPose);
  pm::pack_f32(-50.0f, o, hr + pm::hr::kResetXF32);
  pm::pack_f32(40.0f, o, hr + pm::hr::kResetYF32);
  pm::pack_f32(0.5f, o, hr + pm::hr::kResetThetaF32);
  REQUIRE(modbus_write_registers(c.get(), 0, pm::hr::kCount, hr) == pm::hr::kCount);
  uint16_t g[pm::ir::kCount] = {};
  CHECK(wait_until(
      [&] {
        return modbus_read_input_registers(c.get(), 0, pm::ir::kCount, g) == pm::ir::kCount &&
               g[pm::ir::kCmdDoneSeq] == 1;
      },
      3000));
  CHECK(g[pm::ir::kCmdAcceptedSeq] == 1);
  CHECK(g[pm::ir::kCmdResult] == static_cast<uint16_t>(pm::CommandResult::kOk));
  CHECK(std::abs(pm::unpack_f32(&g[pm::ir::kXF32], o) + 50.0f) < 3.0f);
  CHECK(std::abs(pm::unpack_f32(&g[pm::ir::kYF32], o) - 40.0f) < 3.0f);

  // The filter offers no localisation-on-a-saved-map mode yet: the command reports unsupported.
  REQUIRE(modbus_write_register(c.get(), pm::hr::kCommand, 3) == 1);
  CHECK(wait_until(
      [&] {
        return modbus_read_input_registers(c.get(), 0, pm::ir::kCount, g) == pm::ir::kCount &&
               g[pm::ir::kCmdDoneSeq] == 2;
      },
      3000));
  CHECK(g[pm::ir::kCmdResult] == static_cast<uint16_t>(pm::CommandResult::kUnsupported));
  c.reset();

  const int rc = child.finish(SIGTERM, 10000);
  INFO(child.text());
  CHECK(rc == 0);
  const nlohmann::json j = nlohmann::json::parse(last_line(child.text()), nullptr, false);
  REQUIRE_FALSE(j.is_discarded());
  CHECK(j["port"] == port);
  CHECK(j["commands"] == 2);
  CHECK(j["requests"].get<int>() >= 4);
  CHECK(j["publishes"].get<int>() >= 10);
}

TEST_CASE("modbus-serve --duration stops by itself; bad options fail cleanly") {
  {
    Child child({"modbus-serve", "--port", "0", "--source", "odometry", "--duration", "1",
                 "--quiet", "--json"});
    REQUIRE(child.started());
    const int rc = child.finish(0, 15000);
    INFO(child.text());
    CHECK(rc == 0);
    const nlohmann::json j = nlohmann::json::parse(last_line(child.text()), nullptr, false);
    REQUIRE_FALSE(j.is_discarded());
    CHECK(j["source"] == "odometry");
    CHECK(j["publishes"].get<int>() >= 10);
    CHECK(j["publishes"].get<int>() <= 110);
  }
  {
    Child child({"modbus-serve", "--word-order", "WXYZ", "--duration", "1"});
    REQUIRE(child.started());
    CHECK(child.finish(0, 10000) == 2);
    CHECK(child.text().find("WXYZ") != std::string::npos);
  }
  {
    Child child({"modbus-serve", "--source", "magic", "--duration", "1"});
    REQUIRE(child.started());
    CHECK(child.finish(0, 10000) == 2);
  }
  {
    Child child({"modbus-serve", "--world", "/nonexistent/world.yaml", "--duration", "1"});
    REQUIRE(child.started());
    CHECK(child.finish(0, 10000) == 1);
    CHECK(child.text().find("/nonexistent/world.yaml") != std::string::npos);
  }
  {
    Child child({"modbus-serve", "--bind", "999.1.1.1", "--duration", "1"});
    REQUIRE(child.started());
    CHECK(child.finish(0, 10000) == 1);
    CHECK(child.text().find("999.1.1.1") != std::string::npos);
  }
}
