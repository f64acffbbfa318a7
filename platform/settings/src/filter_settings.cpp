// Filter settings as text: every path (--param, YAML, listings, docs) goes through the estimator's
// table, so the names, parsing and ranges cannot drift apart.
#include "settings/filter_settings.hpp"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>

namespace poleslam::settings {
namespace est = poleslam::estimator;

namespace {

std::string mark_text(const std::string& file, const YAML::Mark& m) {
  if (m.is_null()) return file;
  return file + ":" + std::to_string(m.line + 1) + ":" + std::to_string(m.column + 1);
}

bool fail(std::string* error, const std::string& text) {
  if (error) *error = text;
  return false;
}

/// Markdown table cell: pipes escaped.
std::string cell(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '|') out += '\\';
    out += c;
  }
  return out;
}

std::string unit_of(const est::Setting& s) {
  return s.unit[0] != '\0' && std::strcmp(s.unit, "1") != 0 ? s.unit : "";
}

/// The meaning, and for enums what each word does ("word: meaning", words quoted by `q`).
std::string full_meaning(const est::Setting& s, const char* q) {
  std::string m = s.meaning;
  for (int32_t k = 0; k < s.word_count; ++k) {
    m += std::string(k == 0 ? " (" : "; ") + q + s.words[k].word + q + ": " + s.words[k].meaning;
  }
  return m + (s.word_count > 0 ? ")" : "");
}

std::string padded(std::string s, size_t width) {
  if (s.size() < width) s.resize(width, ' ');
  return s;
}

}  // namespace

bool apply(const std::string& name, const std::string& value, const std::string& where,
           est::FilterConfig* cfg, std::string* error) {
  est::SettingError why;
  if (est::set_setting(cfg, name.c_str(), value.c_str(), &why) != est::Status::kOk) {
    return fail(error, where + ": " + why.text);
  }
  return true;
}

bool apply_param_items(const std::vector<std::string>& items, est::FilterConfig* cfg,
                       std::string* error) {
  for (const std::string& item : items) {
    const size_t eq = item.find('=');
    const std::string where = "--param '" + item + "'";
    if (eq == std::string::npos || eq == 0) return fail(error, where + ": expected NAME=VALUE");
    if (!apply(item.substr(0, eq), item.substr(eq + 1), where, cfg, error)) return false;
  }
  return true;
}

bool apply_yaml_filter(const YAML::Node& filter, const std::string& file, est::FilterConfig* cfg,
                       std::string* error) {
  try {
    if (!filter || filter.IsNull()) return true;
    if (!filter.IsMap()) {
      return fail(error,
                  mark_text(file, filter.Mark()) + ": filter: expected a mapping of NAME: VALUE");
    }
    std::map<std::string, YAML::Mark> seen;
    for (const auto& kv : filter) {
      const std::string at = mark_text(file, kv.first.Mark());
      if (!kv.first.IsScalar()) return fail(error, at + ": filter: a setting name must be a word");
      const std::string name = kv.first.Scalar();
      const auto first = seen.find(name);
      if (first != seen.end()) {
        return fail(error, at + ": " + name + ": set twice (first at line " +
                               std::to_string(first->second.line + 1) + ")");
      }
      seen.emplace(name, kv.first.Mark());
      if (est::find_setting(name.c_str()) == nullptr) {
        // Named at the key's own position, before the value is looked at.
        est::SettingError why;
        est::describe_unknown_setting(name.c_str(), &why);
        return fail(error, at + ": " + why.text);
      }
      if (!kv.second || kv.second.IsNull()) {
        return fail(error, at + ": " + name + ": no value");
      }
      if (!kv.second.IsScalar()) {
        return fail(error,
                    mark_text(file, kv.second.Mark()) + ": " + name + ": expected a single value");
      }
      if (!apply(name, kv.second.Scalar(), mark_text(file, kv.second.Mark()), cfg, error)) {
        return false;
      }
    }
    return true;
  } catch (const YAML::Exception& e) {
    return fail(error, mark_text(file, e.mark) + ": " + e.msg);
  }
}

bool apply_yaml_file(const std::string& path, est::FilterConfig* cfg, std::string* error,
                     const std::vector<std::string>& other_sections) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return fail(error, path + ": cannot open: " + std::strerror(errno));
  std::stringstream text;
  text << in.rdbuf();
  try {
    const YAML::Node root = YAML::Load(text.str());
    if (!root.IsMap()) {
      return fail(error, mark_text(path, root.Mark()) +
                             ": expected a mapping with a 'filter:' section of NAME: VALUE");
    }
    YAML::Node filter;
    bool have_filter = false;
    for (const auto& kv : root) {
      const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : std::string();
      if (key == "filter") {
        if (have_filter) return fail(error, mark_text(path, kv.first.Mark()) + ": filter: twice");
        filter = kv.second;
        have_filter = true;
        continue;
      }
      bool allowed = false;
      for (const std::string& s : other_sections) allowed = allowed || s == key;
      if (!allowed) {
        return fail(error, mark_text(path, kv.first.Mark()) + ": unknown section '" + key +
                               "' (expected 'filter:')");
      }
    }
    if (!have_filter) return fail(error, path + ": no 'filter:' section");
    // Parse into a copy: a file with an error changes nothing.
    est::FilterConfig c = *cfg;
    if (!apply_yaml_filter(filter, path, &c, error)) return false;
    *cfg = c;
    return true;
  } catch (const YAML::Exception& e) {
    return fail(error, mark_text(path, e.mark) + ": " + e.msg);
  }
}

std::string value_text(const est::Setting& s, const est::FilterConfig& cfg) {
  char buf[64];
  est::format_setting_value(s, s.get(cfg), buf, sizeof buf);
  return buf;
}

std::string range_text(const est::Setting& s) {
  char buf[128];
  est::format_setting_range(s, buf, sizeof buf);
  return buf;
}

std::string to_yaml(const est::FilterConfig& cfg) {
  std::ostringstream o;
  o << "# PoleSLAM filter settings, every one with its value (poleslam config --yaml).\n"
       "# --config FILE.yaml reads this back; a file may keep only the lines it changes.\n"
       "# Names, units and ranges: docs/config.md.\n"
       "filter:\n";
  for (const est::Setting* s = est::settings_begin(); s != est::settings_end(); ++s) {
    if (const char* heading = est::setting_group_heading(*s)) {
      o << (s == est::settings_begin() ? "" : "\n") << "  # --- " << heading << "\n";
    }
    const std::string unit = unit_of(*s);
    o << "  # " << s->meaning << "; " << range_text(*s) << (unit.empty() ? "" : " " + unit) << "\n";
    for (int32_t k = 0; k < s->word_count; ++k) {
      o << "  #   " << s->words[k].word << ": " << s->words[k].meaning << "\n";
    }
    o << "  " << s->name << ": " << value_text(*s, cfg) << "\n";
  }
  return o.str();
}

std::string listing(const est::FilterConfig& cfg) {
  std::ostringstream o;
  for (const est::Setting* s = est::settings_begin(); s != est::settings_end(); ++s) {
    if (const char* heading = est::setting_group_heading(*s)) {
      o << (s == est::settings_begin() ? "" : "\n") << heading << ":\n";
    }
    const std::string unit = unit_of(*s);
    const std::string value = value_text(*s, cfg) + (unit.empty() ? "" : " " + unit);
    o << padded("  " + std::string(s->name), 30) << " " << padded(value, 17) << " "
      << padded(range_text(*s), 23) << " " << s->meaning << "\n";
    for (int32_t k = 0; k < s->word_count; ++k) {
      o << padded("", 72) << "  " << s->words[k].word << ": " << s->words[k].meaning << "\n";
    }
  }
  return o.str();
}

std::string markdown() {
  std::ostringstream o;
  o << "# Filter settings\n\n"
       "<!-- Generated by `poleslam config --markdown` from the table in "
       "estimator/src/config_table.cpp.\n"
       "     Do not edit: change the table, then `build/bin/poleslam config --markdown > "
       "docs/config.md`\n"
       "     (a test fails while this file differs from the table). -->\n\n"
       "Every setting of the filter has one name, with its unit in the name, and the same name "
       "works\neverywhere:\n\n"
       "- `--param NAME=VALUE` on `poleslam sim`, `replay` and `bench` (repeatable);\n"
       "- a log's `param,NAME,VALUE` line (docs/log_format.md);\n"
       "- the `filter:` mapping of a YAML file, `--config FILE.yaml` on `sim`, `replay` and "
       "`bench`\n"
       "  (`poleslam config --yaml` prints every setting with its default; the daemon's "
       "configuration\n  file has the same `filter:` section).\n\n"
       "Precedence, lowest first: the defaults below; what the world (`sim`) or the log's "
       "`param` lines\n(`replay`) say; `--config`; `--param` and the shorthands `--mode`, "
       "`--particles`, `--seed`,\n`--threads`. `poleslam config [--config FILE] [--param ...]` "
       "lists the result.\n\n"
       "An unknown or misspelled name is an error that names the file and line (or the "
       "option) and the\nnearest known name; a value outside its range is an error that "
       "names the range. Ranges:\n`[a, b]` includes the limits, `(a, b)` excludes them. "
       "Beyond the ranges, `validate()` requires\n`max_range_m > min_range_m` and "
       "`new_landmark_mahalanobis2 >= gate_mahalanobis2`.\n";
  for (const est::Setting* s = est::settings_begin(); s != est::settings_end(); ++s) {
    if (const char* heading = est::setting_group_heading(*s)) {
      o << "\n## " << heading << "\n\n"
        << "| name | default | unit | valid | meaning |\n|---|---|---|---|---|\n";
    }
    o << "| `" << s->name << "` | `" << value_text(*s, est::FilterConfig{}) << "` | "
      << cell(unit_of(*s)) << " | " << cell(range_text(*s)) << " | " << cell(full_meaning(*s, "`"))
      << " |\n";
  }
  return o.str();
}

}  // namespace poleslam::settings
