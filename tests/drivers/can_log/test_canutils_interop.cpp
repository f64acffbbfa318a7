// Interop with can-utils: a log we write is accepted by log2asc, and a log that can-utils
// itself writes (asc2log) parses to the same frames. Skipped when the tools are missing.
#include <doctest/doctest.h>

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "can_log/candump.hpp"
#include "test_support.hpp"

using poleslam::hal::CanFrame;
using poleslam::hal::Status;
namespace cl = poleslam::drivers::can_log;

namespace {
bool have_tool(const char* name) {
  const std::string cmd = std::string("command -v ") + name + " >/dev/null 2>&1";
  return std::system(cmd.c_str()) == 0;
}
std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}
}  // namespace

TEST_CASE("our log -> log2asc -> asc2log -> our parser gives the same frames") {
  if (!have_tool("log2asc") || !have_tool("asc2log")) {
    poleslam::test::request_skip("can-utils log2asc/asc2log not installed");
    return;
  }
  char dir_template[] = "/tmp/poleslam_canutils_XXXXXX";
  const char* dir = ::mkdtemp(dir_template);
  REQUIRE(dir != nullptr);
  const std::string ours = std::string(dir) + "/ours.log";
  const std::string asc = std::string(dir) + "/ours.asc";
  const std::string theirs = std::string(dir) + "/theirs.log";

  std::vector<CanFrame> frames;
  for (int k = 0; k < 20; ++k) {
    CanFrame f;
    f.id = k % 3 == 0 ? 0x080u : (k % 3 == 1 ? 0x181u : (0x1ABCDEFu | CanFrame::kExtendedFlag));
    f.dlc = static_cast<uint8_t>(k % 9);
    for (int i = 0; i < f.dlc; ++i) f.data[i] = static_cast<uint8_t>(k * 17 + i);
    f.stamp_us = 1700000000000000ull + static_cast<uint64_t>(k) * 1250u;
    frames.push_back(f);
  }
  {
    std::ofstream out(ours);
    for (const CanFrame& f : frames) out << cl::to_candump_line(f, "can0");
  }
  const std::string c1 = "log2asc -I " + ours + " -O " + asc + " can0 2>/dev/null";
  REQUIRE(std::system(c1.c_str()) == 0);
  const std::string asc_text = slurp(asc);
  // log2asc wrote one ASC line per frame (it rejects lines it cannot read by skipping them).
  size_t rx_lines = 0;
  for (size_t p = asc_text.find(" Rx "); p != std::string::npos; p = asc_text.find(" Rx ", p + 1))
    ++rx_lines;
  CHECK(rx_lines == frames.size());
  const std::string c2 = "asc2log -I " + asc + " -O " + theirs + " 2>/dev/null";
  REQUIRE(std::system(c2.c_str()) == 0);

  std::vector<cl::CandumpRecord> recs;
  cl::ParseError e;
  REQUIRE_MESSAGE(cl::parse_candump_text(slurp(theirs), &recs, &e) == Status::kOk, cl::describe(e));
  REQUIRE(recs.size() == frames.size());
  for (size_t i = 0; i < frames.size(); ++i) {
    CAPTURE(i);
    CHECK(recs[i].frame.id == frames[i].id);
    CHECK(recs[i].frame.dlc == frames[i].dlc);
    CHECK(std::memcmp(recs[i].frame.data, frames[i].data, frames[i].dlc) == 0);
    // asc2log rebases absolute time; relative timing survives (ASC keeps 6 decimals).
    CHECK(recs[i].frame.stamp_us - recs[0].frame.stamp_us ==
          frames[i].stamp_us - frames[0].stamp_us);
  }
  std::remove(ours.c_str());
  std::remove(asc.c_str());
  std::remove(theirs.c_str());
  ::rmdir(dir);
}
