// platform/sim/yaml_fields.hpp: typed reads of YAML fields whose errors name the line and the
// field, for the world files (world_yaml.cpp) and the suite files (platform/suite).
//
// Every reader throws FieldError (never a yaml-cpp exception for a type problem); the caller
// catches it once and prints "FILE:LINE: message". Host tooling.
#pragma once

#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <functional>
#include <set>
#include <stdexcept>
#include <string>

namespace poleslam::sim::yaml {

struct FieldError : std::runtime_error {
  FieldError(const YAML::Node& n, const std::string& what);
  int line;  ///< 1-based line of the node (0 if unknown)
};

/// A finite number.
double number(const YAML::Node& n, const std::string& field);
/// An integer within +-2e9.
int32_t integer(const YAML::Node& n, const std::string& field);
bool boolean(const YAML::Node& n, const std::string& field);
/// A scalar, as text.
std::string text(const YAML::Node& n, const std::string& field);
/// Every key of `map` must be in `allowed` (typos are errors, not silently ignored).
void check_keys(const YAML::Node& map, const std::string& field,
                const std::set<std::string>& allowed);
/// Calls f(item, "key[i]") for each item of the list root[key]; absent is fine.
template <typename F>
void each(const YAML::Node& root, const char* key, F&& f) {
  const YAML::Node seq = root[key];
  if (!seq) return;
  if (!seq.IsSequence()) throw FieldError(seq, std::string(key) + ": expected a list");
  for (size_t i = 0; i < seq.size(); ++i)
    f(seq[i], std::string(key) + "[" + std::to_string(i) + "]");
}

/// Loads `text` and calls parse(root). Every exception (FieldError, yaml-cpp syntax errors,
/// anything else) becomes *error = "NAME:LINE: message" (no LINE when unknown). @return false then.
bool parse_document(const std::string& text, const std::string& name,
                    const std::function<void(const YAML::Node&)>& parse, std::string* error);

/// Reads a whole file. @return false with *error = "PATH: cannot open <what>" or "PATH: read
/// error".
bool read_file(const std::string& path, const std::string& what, std::string* text,
               std::string* error);

}  // namespace poleslam::sim::yaml
