// libFuzzer: the settings table's text parsing (estimator/config_table.hpp) on arbitrary bytes.
// Properties: never crashes or reads out of bounds; a value it accepts is in its row's range and
// formats to text that parses back to the same bits; a name it does not know is refused.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

#include "estimator/config_table.hpp"

namespace est = poleslam::estimator;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const int32_t n = est::setting_count();
  // First byte: the row; the rest: the value (and, as a second try, a name).
  const est::Setting& s = est::settings_begin()[data[0] % n];
  const std::string text(reinterpret_cast<const char*>(data + 1), size - 1);
  est::SettingValue v;
  est::SettingError why;
  if (est::parse_setting(s, text.c_str(), &v, &why) == est::Status::kOk) {
    if (est::check_setting(s, v, nullptr) != est::Status::kOk) __builtin_trap();
    char buf[64];
    const int32_t len = est::format_setting_value(s, v, buf, sizeof buf);
    if (len <= 0 || len >= static_cast<int32_t>(sizeof buf)) __builtin_trap();
    est::SettingValue back;
    if (est::parse_setting(s, buf, &back, nullptr) != est::Status::kOk) __builtin_trap();
    if (std::memcmp(&back.f, &v.f, sizeof v.f) != 0 || back.i != v.i || back.u != v.u ||
        back.b != v.b)
      __builtin_trap();
  } else if (why.text[0] == '\0') {
    __builtin_trap();  // every refusal says why
  }
  est::FilterConfig c;
  const bool known = est::find_setting(text.c_str()) != nullptr;
  const est::Status st = est::set_setting(&c, text.c_str(), "1", &why);
  if (!known && st == est::Status::kOk) __builtin_trap();
  (void)est::nearest_setting(text.c_str());
  return 0;
}
