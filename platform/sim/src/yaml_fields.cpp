// Typed YAML field readers (sim/yaml_fields.hpp).
#include "sim/yaml_fields.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

namespace poleslam::sim {

namespace yaml {

FieldError::FieldError(const YAML::Node& n, const std::string& what)
    : std::runtime_error(what), line(n.Mark().line + 1) {}

double number(const YAML::Node& n, const std::string& field) {
  if (!n.IsScalar()) throw FieldError(n, field + ": expected a number");
  double v = 0.0;
  try {
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    throw FieldError(n, field + ": '" + n.Scalar() + "' is not a number");
  }
  if (!std::isfinite(v)) throw FieldError(n, field + ": must be finite");
  return v;
}

int32_t integer(const YAML::Node& n, const std::string& field) {
  const double v = number(n, field);
  if (v != std::floor(v) || std::fabs(v) > 2e9)
    throw FieldError(n, field + ": expected an integer");
  return static_cast<int32_t>(v);
}

bool boolean(const YAML::Node& n, const std::string& field) {
  if (!n.IsScalar()) throw FieldError(n, field + ": expected true or false");
  try {
    return n.as<bool>();
  } catch (const YAML::Exception&) {
    throw FieldError(n, field + ": expected true or false");
  }
}

std::string text(const YAML::Node& n, const std::string& field) {
  if (!n.IsScalar()) throw FieldError(n, field + ": expected a text value");
  return n.Scalar();
}

void check_keys(const YAML::Node& map, const std::string& field,
                const std::set<std::string>& allowed) {
  for (const auto& kv : map) {
    const std::string key = kv.first.Scalar();
    if (allowed.count(key) == 0) throw FieldError(kv.first, field + ": unknown key '" + key + "'");
  }
}

bool parse_document(const std::string& text, const std::string& name,
                    const std::function<void(const YAML::Node&)>& parse, std::string* error) {
  auto fail = [&](int line, const std::string& m) {
    if (error) *error = name + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": " + m;
    return false;
  };
  try {
    parse(YAML::Load(text));
  } catch (const FieldError& e) {
    return fail(e.line, e.what());
  } catch (const YAML::Exception& e) {
    return fail(e.mark.line + 1, e.msg);
  } catch (const std::exception& e) {
    return fail(0, e.what());
  }
  return true;
}

bool read_file(const std::string& path, const std::string& what, std::string* text,
               std::string* error) {
  std::ifstream f(path, std::ios::binary);
  if (!f) {
    if (error) *error = path + ": cannot open " + what;
    return false;
  }
  std::ostringstream ss;
  ss << f.rdbuf();
  if (f.bad()) {
    if (error) *error = path + ": read error";
    return false;
  }
  *text = ss.str();
  return true;
}

}  // namespace yaml

}  // namespace poleslam::sim
