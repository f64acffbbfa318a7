// libFuzzer: candump -l parser on arbitrary text. Properties: never crashes or reads out of
// bounds; a line that parses formats back to a line that parses to the same frame.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string_view>
#include <vector>

#include "can_log/candump.hpp"

namespace cl = poleslam::drivers::can_log;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  std::vector<cl::CandumpRecord> recs;
  cl::ParseError err;
  (void)cl::parse_candump_text(text, &recs, &err);
  for (const cl::CandumpRecord& r : recs) {
    char buf[cl::kMaxLineLen + 1];
    const size_t n = cl::format_candump_line(r, buf, sizeof(buf));
    if (n == 0) __builtin_trap();  // everything the parser accepts must be writable
    cl::CandumpRecord back;
    if (cl::parse_candump_line(std::string_view(buf, n), &back, nullptr) !=
        poleslam::hal::Status::kOk)
      __builtin_trap();
    if (back.frame.id != r.frame.id || back.frame.dlc != r.frame.dlc ||
        back.frame.stamp_us != r.frame.stamp_us ||
        std::strncmp(back.iface, r.iface, sizeof(r.iface)) != 0)
      __builtin_trap();
    if ((r.frame.id & poleslam::hal::CanFrame::kRtrFlag) == 0 &&
        std::memcmp(back.frame.data, r.frame.data, r.frame.dlc) != 0)
      __builtin_trap();
  }
  cl::CandumpRecord one;
  (void)cl::parse_candump_line(text, &one, &err);
  return 0;
}
