// estimator/config_table.hpp: every user-settable field of FilterConfig, once, by one name.
//
// One row per setting: a flat snake_case name with its unit in the name (`sigma_range_m`), the
// unit, the type, the valid range, a one-line meaning and a typed getter/setter. The default is
// never written here: it is read from `FilterConfig{}`. `--param NAME=VALUE`, a log's
// `param,NAME,VALUE` line, the `filter:` mapping of a YAML file and docs/config.md all go through
// this table, so a name means the same thing everywhere and an unknown name is an error
// everywhere. Cross-field rules (max_range_m > min_range_m, ...) live in validate().
//
// Adding a setting: one row in estimator/src/config_table.cpp. tests/estimator/test_config_table
// fails while a field of FilterConfig has no row.
//
// Pure functions over static data: no allocation, no exceptions, callable from any thread.
#pragma once

#include <cstdint>

#include "estimator/config.hpp"
#include "estimator/status.hpp"

namespace poleslam::estimator {

enum class SettingType : uint8_t {
  kFloat = 0,   ///< float, finite
  kInt32 = 1,   ///< int32_t
  kUint64 = 2,  ///< uint64_t (decimal)
  kBool = 3,    ///< `true` / `false`
  kEnum = 4,    ///< one word of Setting::words
};

/// How an end of a setting's range is bounded.
enum class Bound : uint8_t {
  kNone = 0,       ///< unbounded (only finiteness is required of floats)
  kInclusive = 1,  ///< the limit itself is valid
  kExclusive = 2,  ///< values must differ from the limit
};

/// One word of an enum setting and the enumerator it stands for.
struct EnumWord {
  const char* word;
  int32_t value;        ///< the enumerator's underlying value
  const char* meaning;  ///< one line
};

/// A setting's value in its own type; only the member named by the row's type is meaningful.
/// Enums use `i` (the enumerator's value), bools `b`.
struct SettingValue {
  float f = 0.0f;
  int32_t i = 0;
  uint64_t u = 0;
  bool b = false;
};

struct Setting {
  const char* name;  ///< flat snake_case, unit in the name
  const char* unit;  ///< "m", "rad", "m/s", "1" (dimensionless), "" (words, flags)
  SettingType type;
  Bound lower;  ///< kFloat / kInt32 / kUint64 only
  double min;
  Bound upper;
  double max;
  const EnumWord* words;  ///< kEnum only
  int32_t word_count;
  const char* meaning;  ///< one line, for docs/config.md and `poleslam config`
  const char* invalid;  ///< static "NAME: out of its range ..." for validate()'s const char* why
  SettingValue (*get)(const FilterConfig& config);
  void (*set)(FilterConfig* config, const SettingValue& value);  ///< no checks: see parse/check
};

/// Fixed-size message buffer for errors (NUL-terminated, truncated if longer).
struct SettingError {
  char text[256] = {};
};

/// All rows, in documentation order (grouped as in FilterConfig).
const Setting* settings_begin();
const Setting* settings_end();
int32_t setting_count();

/// The row named exactly `name`, or nullptr.
const Setting* find_setting(const char* name);
/// The row whose name is closest to `name` (edit distance), for "did you mean ...?"; nullptr when
/// no name is close enough to be a plausible misspelling.
const Setting* nearest_setting(const char* name);

/// "unknown setting 'NAME' (did you mean 'X'?)": the message set_setting gives for a name that
/// is not in the table.
void describe_unknown_setting(const char* name, SettingError* why);

/// The heading of the group of rows that starts at `s` ("Sensor model"), or nullptr when `s`
/// continues the group above it (listings and docs/config.md are grouped by these).
const char* setting_group_heading(const Setting& s);

/// The row's default: its value in `FilterConfig{}`.
SettingValue setting_default(const Setting& s);

/// Parses `text` (surrounding blanks ignored) as a value of `s` and checks its range.
/// @return kOk; kInvalidArgument with why->text "NAME: ..." (not a number, not finite, out of the
///         range, which it names, or not one of the words). `why` may be null.
Status parse_setting(const Setting& s, const char* text, SettingValue* out, SettingError* why);
/// Range / word check of a value already in the row's type (what parse_setting checks last).
Status check_setting(const Setting& s, const SettingValue& v, SettingError* why);

/// Finds `name`, parses `text` and stores it into *config. Unknown names give kInvalidArgument
/// with "unknown setting 'NAME'" and the nearest known name ("did you mean 'X'?").
Status set_setting(FilterConfig* config, const char* name, const char* text, SettingError* why);

/// Writes the value as text that parse_setting reads back to the same bits (floats: the shortest
/// such decimal). @return the length (as snprintf), the text truncated to `size`.
int32_t format_setting_value(const Setting& s, const SettingValue& v, char* buf, int32_t size);
/// The valid values as text: "(0, +inf)", "[1, 4194304]", "thesis | fastslam1", "true | false".
int32_t format_setting_range(const Setting& s, char* buf, int32_t size);

/// The first row whose value in `config` is out of its range (check_setting), or nullptr.
const Setting* first_invalid_setting(const FilterConfig& config);

/// Every row in range (the table's checks) plus validate()'s cross-field rules, with a message
/// that names the setting and its range. @return kOk or kInvalidArgument.
Status validate_settings(const FilterConfig& config, SettingError* why);

}  // namespace poleslam::estimator
