// platform/settings/filter_settings.hpp: filter settings from text, for every host entry point.
//
// The names, types, defaults and ranges are the estimator's table (estimator/config_table.hpp);
// this layer adds where a value came from to each error ("run.yaml:12:3: ...", "--param
// 'x=1': ..."), reads the `filter:` mapping of a YAML document and writes the table out as a
// listing, a YAML document of every setting and docs/config.md.
//
// Precedence is the caller's order of calls (later wins); sim and replay apply, lowest first:
// defaults, what the world or the log's param lines say, --config FILE.yaml, --param.
//
// Host code: allocates, single-threaded use; yaml-cpp exceptions never leave this library.
#pragma once

#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "estimator/config.hpp"
#include "estimator/config_table.hpp"

namespace poleslam::settings {

/// Applies NAME=VALUE. @return false with *error "WHERE: message" (unknown name with the
/// nearest known one, not a number, out of range with the range).
bool apply(const std::string& name, const std::string& value, const std::string& where,
           estimator::FilterConfig* cfg, std::string* error);

/// `--param NAME=VALUE` items, in order. Errors read "--param 'ITEM': message".
bool apply_param_items(const std::vector<std::string>& items, estimator::FilterConfig* cfg,
                       std::string* error);

/// Reads a YAML file whose top level is a mapping with a `filter:` mapping of NAME: VALUE.
/// Top-level keys other than `filter` and those in `other_sections` (the daemon's own) are
/// errors. Errors read "FILE:LINE:COLUMN: message". A setting given twice is an error.
bool apply_yaml_file(const std::string& path, estimator::FilterConfig* cfg, std::string* error,
                     const std::vector<std::string>& other_sections = {});

/// The `filter:` mapping of a document the caller loaded (a null node sets nothing); `file`
/// names it in errors.
bool apply_yaml_filter(const YAML::Node& filter, const std::string& file,
                       estimator::FilterConfig* cfg, std::string* error);

/// The value of one setting in `cfg`, as text that every reader above accepts back exactly.
std::string value_text(const estimator::Setting& s, const estimator::FilterConfig& cfg);
/// The valid values of one setting: "(0, +inf)", "thesis | fastslam1".
std::string range_text(const estimator::Setting& s);

/// A complete, commented YAML document of every setting's value in `cfg` (`poleslam config
/// --yaml`); apply_yaml_file reads it back to the same configuration.
std::string to_yaml(const estimator::FilterConfig& cfg);
/// One line per setting: name, value, unit, valid range, meaning (`poleslam config`).
std::string listing(const estimator::FilterConfig& cfg);
/// docs/config.md, generated from the table (`poleslam config --markdown`).
std::string markdown();

}  // namespace poleslam::settings
