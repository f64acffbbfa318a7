// The settings table: one row per FilterConfig field, parsing, ranges, messages.
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <new>
#include <set>
#include <string>
#include <type_traits>
#include <vector>

#include "estimator/config_table.hpp"
#include "setting_samples.hpp"

using namespace poleslam::estimator;
using poleslam::test::non_default_value;
using poleslam::test::same_value;
using poleslam::test::setting_text;

namespace {

std::vector<const Setting*> rows() {
  std::vector<const Setting*> out;
  for (const Setting* s = settings_begin(); s != settings_end(); ++s) out.push_back(s);
  return out;
}

const Setting& row(const char* name) {
  const Setting* s = find_setting(name);
  REQUIRE_MESSAGE(s != nullptr, name);
  return *s;
}

std::string set_error(FilterConfig* c, const char* name, const char* text) {
  SettingError why;
  CHECK(set_setting(c, name, text, &why) == Status::kInvalidArgument);
  return why.text;
}

// Two values of the row's type that differ in every byte of the field.
SettingValue byte_pattern(const Setting& s, uint8_t b) {
  SettingValue v;
  uint32_t u32;
  std::memset(&u32, b, sizeof u32);
  std::memcpy(&v.f, &u32, sizeof v.f);  // 0x11111111 and 0x22222222 are normal floats
  v.i = static_cast<int32_t>(u32);      // enums keep the low byte(s) their type has
  std::memset(&v.u, b, sizeof v.u);
  v.b = b != 0x11;
  (void)s;
  return v;
}

}  // namespace

TEST_CASE("every field of FilterConfig has exactly one row") {
  static_assert(std::is_trivially_copyable<FilterConfig>::value, "byte-wise test needs it");
  constexpr size_t kSize = sizeof(FilterConfig);
  // Padding: the bytes the constructor leaves as they were (built over 0x00 and over 0xFF).
  alignas(FilterConfig) unsigned char zeros[kSize];
  alignas(FilterConfig) unsigned char ones[kSize];
  std::memset(zeros, 0x00, kSize);
  std::memset(ones, 0xFF, kSize);
  new (zeros) FilterConfig;
  new (ones) FilterConfig;
  std::vector<int> owner(kSize, -1);
  const std::vector<const Setting*> all = rows();
  for (size_t r = 0; r < all.size(); ++r) {
    const Setting& s = *all[r];
    alignas(FilterConfig) unsigned char a[kSize];
    alignas(FilterConfig) unsigned char b[kSize];
    std::memcpy(a, zeros, kSize);
    std::memcpy(b, zeros, kSize);
    s.set(reinterpret_cast<FilterConfig*>(a), byte_pattern(s, 0x11));
    s.set(reinterpret_cast<FilterConfig*>(b), byte_pattern(s, 0x22));
    int touched = 0;
    for (size_t i = 0; i < kSize; ++i) {
      if (a[i] == b[i]) continue;
      ++touched;
      INFO(std::string(s.name) << " writes byte " << i << ", already written by row "
                               << std::string(owner[i] >= 0 ? all[owner[i]]->name : "-"));
      CHECK(owner[i] == -1);
      owner[i] = static_cast<int>(r);
    }
    INFO(std::string(s.name));
    CHECK(touched > 0);
  }
  int padding = 0;
  for (size_t i = 0; i < kSize; ++i) {
    const bool is_padding = zeros[i] != ones[i];
    padding += is_padding ? 1 : 0;
    // A field without a row: its bytes belong to no row and are not padding.
    INFO("byte " << i << " of FilterConfig belongs to no settings row");
    CHECK((owner[i] >= 0 || is_padding));
  }
  CHECK(padding < static_cast<int>(kSize / 4));  // sanity: the 0x00/0xFF probe found members
}

TEST_CASE("names are unique flat snake_case; defaults are valid and come from FilterConfig{}") {
  std::set<std::string> names;
  for (const Setting* s : rows()) {
    INFO(std::string(s->name));
    CHECK(names.insert(s->name).second);
    for (const char* p = s->name; *p; ++p) {
      CHECK(((*p >= 'a' && *p <= 'z') || (*p >= '0' && *p <= '9') || *p == '_'));
    }
    CHECK(std::strlen(s->meaning) > 5);
    CHECK(check_setting(*s, setting_default(*s), nullptr) == Status::kOk);
    CHECK(find_setting(s->name) == s);
  }
  CHECK(names.size() == static_cast<size_t>(setting_count()));
  // The first row opens a group; there are several groups.
  CHECK(setting_group_heading(*settings_begin()) != nullptr);
  int groups = 0;
  for (const Setting* s : rows()) groups += setting_group_heading(*s) != nullptr ? 1 : 0;
  CHECK(groups >= 5);
  // Defaults are FilterConfig{}'s, not a second copy.
  CHECK(setting_default(row("sigma_range_m")).f == FilterConfig{}.sensor.sigma_range_m);
  CHECK(setting_default(row("particles")).i == FilterConfig{}.particles);
  const char* why = "x";
  CHECK(validate(FilterConfig{}, &why) == Status::kOk);
  CHECK(why == nullptr);
}

TEST_CASE("every row: a non-default value formats, parses back bit-exact and lands in its field") {
  for (const Setting* s : rows()) {
    INFO(std::string(s->name));
    const SettingValue d = setting_default(*s);
    const SettingValue v = non_default_value(*s);
    REQUIRE_FALSE(same_value(*s, v, d));
    const std::string text = setting_text(*s, v);
    SettingValue back;
    SettingError why;
    REQUIRE_MESSAGE(parse_setting(*s, text.c_str(), &back, &why) == Status::kOk, why.text);
    CHECK(same_value(*s, v, back));
    FilterConfig c;
    REQUIRE_MESSAGE(set_setting(&c, s->name, (" " + text + " ").c_str(), &why) == Status::kOk,
                    why.text);
    CHECK(same_value(*s, s->get(c), v));
    // Only this row changed.
    for (const Setting* other : rows()) {
      if (other != s) CHECK(same_value(*other, other->get(c), setting_default(*other)));
    }
    // The default formats to the same text as it parses from.
    const std::string dtext = setting_text(*s, d);
    REQUIRE(parse_setting(*s, dtext.c_str(), &back, &why) == Status::kOk);
    CHECK(same_value(*s, d, back));
  }
}

TEST_CASE("floats format as the shortest decimal that reads back") {
  struct Case {
    const char* setting;
    float value;
    const char* text;
  };
  const Case cases[] = {
      {"sigma_range_m", 0.015f, "0.015"},
      {"fov_rad", 3.14159265f, "3.1415927"},
      // Whole numbers and moderate magnitudes without an exponent (was "3e+01", "1e+02").
      {"max_range_m", 30.0f, "30"},
      {"max_range_m", 100.0f, "100"},
      {"sigma_range_m", 0.0005f, "0.0005"},
      // Far from 1 the exponent stays: it is the shorter and the clearer text.
      {"sigma_range_m", 1e-6f, "1e-06"},
  };
  for (const Case& c : cases) {
    CAPTURE(c.text);
    char buf[48];
    SettingValue v;
    v.f = c.value;
    format_setting_value(row(c.setting), v, buf, sizeof buf);
    CHECK(std::string(buf) == c.text);
  }
}

TEST_CASE("NaN, infinity, garbage and out-of-range values are refused, naming the range") {
  FilterConfig c;
  CHECK(set_error(&c, "sigma_range_m", "nan").find("not a finite number") != std::string::npos);
  CHECK(set_error(&c, "sigma_range_m", "inf").find("sigma_range_m") != std::string::npos);
  CHECK(set_error(&c, "sigma_range_m", "1e60").find("float") != std::string::npos);
  CHECK(set_error(&c, "sigma_range_m", "0.01x").find("not a number") != std::string::npos);
  CHECK(set_error(&c, "sigma_range_m", "").find("empty") != std::string::npos);
  std::string e = set_error(&c, "sigma_range_m", "-1");
  CHECK(e.find("(0, +inf)") != std::string::npos);
  CHECK(e.find("sigma_range_m") != std::string::npos);
  e = set_error(&c, "sigma_range_m", "0");
  CHECK(e.find("(0, +inf)") != std::string::npos);
  e = set_error(&c, "resample_neff_ratio", "1.5");
  CHECK(e.find("[0, 1]") != std::string::npos);
  e = set_error(&c, "fov_rad", "7");
  CHECK(e.find("(0, 6.2832]") != std::string::npos);
  e = set_error(&c, "particles", "0");
  CHECK(e.find("[1, 4194304]") != std::string::npos);
  e = set_error(&c, "particles", "99999999999");
  CHECK(e.find("[1, 4194304]") != std::string::npos);
  CHECK(set_error(&c, "particles", "1.5").find("not an integer") != std::string::npos);
  CHECK(set_error(&c, "confirm_seen", "129").find("[1, 128]") != std::string::npos);
  CHECK(set_error(&c, "seed", "-1").find("not an unsigned integer") != std::string::npos);
  CHECK(set_error(&c, "seed", "99999999999999999999").find("2^64") != std::string::npos);
  e = set_error(&c, "mode", "fastslam3");
  CHECK(e.find("thesis | fastslam1 | fastslam2") != std::string::npos);
  e = set_error(&c, "map_full_policy", "evict");
  CHECK(e.find("drop | replace_tentative | replace_stale") != std::string::npos);
  // Nothing was stored by the failed calls.
  const FilterConfig d;
  CHECK(c.sensor.sigma_range_m == d.sensor.sigma_range_m);
  CHECK(c.particles == d.particles);
  CHECK(c.seed == d.seed);
}

TEST_CASE("an unknown name suggests the nearest known one") {
  FilterConfig c;
  CHECK(set_error(&c, "track_m", "0.5").find("did you mean 'track_width_m'") != std::string::npos);
  CHECK(set_error(&c, "sigma_range", "0.5").find("'sigma_range_m'") != std::string::npos);
  CHECK(set_error(&c, "sensor.sigma_range_m", "0.5").find("'sigma_range_m'") != std::string::npos);
  CHECK(set_error(&c, "partcles", "5").find("'particles'") != std::string::npos);
  const std::string e = set_error(&c, "nonsense", "1");
  CHECK(e.find("unknown setting 'nonsense'") != std::string::npos);
  CHECK(e.find("did you mean") == std::string::npos);
  CHECK(nearest_setting(std::string(500, 'x').c_str()) == nullptr);
}

TEST_CASE("validate: single settings through the table, cross-field rules by name") {
  FilterConfig c;
  const char* why = nullptr;
  c.fastslam.confirm_seen = 0;
  CHECK(validate(c, &why) == Status::kInvalidArgument);
  CHECK(std::strstr(why, "confirm_seen") != nullptr);
  SettingError full;
  CHECK(validate_settings(c, &full) == Status::kInvalidArgument);
  CHECK(std::string(full.text).find("[1, 128]") != std::string::npos);
  c = FilterConfig{};
  c.sensor.min_range_m = 9.0f;  // each in range, but min >= max
  CHECK(validate(c, &why) == Status::kInvalidArgument);
  CHECK(std::strstr(why, "max_range_m") != nullptr);
  CHECK(validate_settings(c, &full) == Status::kInvalidArgument);
  CHECK(std::string(full.text).find("min_range_m") != std::string::npos);
  c = FilterConfig{};
  c.map_full = static_cast<MapFullPolicy>(7);
  CHECK(validate(c, &why) == Status::kInvalidArgument);
  CHECK(std::strstr(why, "map_full_policy") != nullptr);
  c = FilterConfig{};
  c.motion.twist_w_per_v = -1.0f;  // a field validate() once lumped with others
  CHECK(validate(c, &why) == Status::kInvalidArgument);
  CHECK(std::strstr(why, "twist_w_per_v_rad_per_m") != nullptr);
}
