// A valid, non-default value for any row of the settings table (estimator/config_table.hpp), so
// that round-trip tests (--param, log param lines, YAML) can tell "read back" from "left alone".
#pragma once

#include <cstring>
#include <string>

#include "estimator/config_table.hpp"

namespace poleslam::test {

inline estimator::SettingValue non_default_value(const estimator::Setting& s) {
  using estimator::SettingType;
  using estimator::Status;
  estimator::SettingValue d = estimator::setting_default(s);
  estimator::SettingValue v = d;
  switch (s.type) {
    case SettingType::kFloat: {
      const float candidates[] = {d.f * 1.5f + 0.25f, d.f * 0.5f, d.f - 0.25f,
                                  static_cast<float>(0.5 * (s.min + s.max)),
                                  static_cast<float>(s.min) + 1e-3f};
      for (float c : candidates) {
        v.f = c;
        if (c != d.f && estimator::check_setting(s, v, nullptr) == Status::kOk) return v;
      }
      break;
    }
    case SettingType::kInt32:
      v.i = d.i + 1;
      if (estimator::check_setting(s, v, nullptr) == Status::kOk) return v;
      v.i = d.i - 1;
      if (estimator::check_setting(s, v, nullptr) == Status::kOk) return v;
      break;
    case SettingType::kUint64:
      v.u = d.u + 7;
      return v;
    case SettingType::kBool:
      v.b = !d.b;
      return v;
    case SettingType::kEnum:
      for (int32_t k = 0; k < s.word_count; ++k) {
        if (s.words[k].value != d.i) {
          v.i = s.words[k].value;
          return v;
        }
      }
      break;
  }
  return d;  // no other valid value: callers CHECK that the value differs
}

/// Same value (the member the row's type names)?
inline bool same_value(const estimator::Setting& s, const estimator::SettingValue& a,
                       const estimator::SettingValue& b) {
  using estimator::SettingType;
  switch (s.type) {
    case SettingType::kFloat:
      return std::memcmp(&a.f, &b.f, sizeof a.f) == 0;
    case SettingType::kInt32:
    case SettingType::kEnum:
      return a.i == b.i;
    case SettingType::kUint64:
      return a.u == b.u;
    case SettingType::kBool:
      return a.b == b.b;
  }
  return false;
}

/// The value as the text every reader accepts.
inline std::string setting_text(const estimator::Setting& s, const estimator::SettingValue& v) {
  char buf[64];
  estimator::format_setting_value(s, v, buf, sizeof buf);
  return buf;
}

}  // namespace poleslam::test
