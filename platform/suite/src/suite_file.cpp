// Suite files -> Suite. yaml-cpp throws; sim::yaml::parse_document turns every exception into a
// message naming the file and line.
#include "suite/suite_file.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <set>
#include <sstream>

#include "settings/filter_settings.hpp"
#include "sim/yaml_fields.hpp"
#include "suite/run.hpp"

namespace poleslam::suite {
namespace {

using sim::yaml::FieldError;

std::string format_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%g", v);
  return buf;
}

bool parse_u64(const std::string& s, uint64_t* out) {
  if (s.empty() || s.find_first_not_of("0123456789") != std::string::npos) return false;
  errno = 0;
  char* end = nullptr;
  const unsigned long long v = std::strtoull(s.c_str(), &end, 10);
  if (errno != 0 || *end != '\0') return false;
  *out = v;
  return true;
}

std::string trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t");
  if (a == std::string::npos) return std::string();
  const size_t b = s.find_last_not_of(" \t");
  return s.substr(a, b - a + 1);
}

/// Comma-separated items, trimmed; empty text gives one empty item (an error for the callers).
std::vector<std::string> split_commas(const std::string& text) {
  std::vector<std::string> parts;
  if (trim(text).empty()) return {std::string()};
  std::string item;
  std::istringstream in(text);
  while (std::getline(in, item, ',')) parts.push_back(trim(item));
  if (!text.empty() && text.back() == ',') parts.emplace_back();
  return parts;
}

Goal parse_goal(const YAML::Node& n, const std::string& field,
                const std::vector<std::string>& known_scores) {
  if (!n.IsMap()) throw FieldError(n, field + ": expected {score, max | min | max_ratio, ...}");
  sim::yaml::check_keys(n, field, {"score", "max", "min", "max_ratio", "stat", "scale"});
  Goal g;
  g.line = n.Mark().line + 1;
  if (!n["score"]) throw FieldError(n, field + ": needs score");
  g.score = sim::yaml::text(n["score"], field + ".score");
  if (std::find(known_scores.begin(), known_scores.end(), g.score) == known_scores.end()) {
    throw FieldError(n["score"], field + ".score: unknown score '" + g.score +
                                     "' for this world's simulator (docs/eval.md lists them)");
  }
  int bounds = 0;
  const struct {
    const char* key;
    Goal::Bound bound;
  } kinds[] = {{"max", Goal::Bound::kMax},
               {"min", Goal::Bound::kMin},
               {"max_ratio", Goal::Bound::kMaxRatio}};
  for (const auto& k : kinds) {
    if (!n[k.key]) continue;
    ++bounds;
    g.bound = k.bound;
    g.value = sim::yaml::number(n[k.key], field + "." + k.key);
  }
  if (bounds != 1) throw FieldError(n, field + ": needs exactly one of max, min, max_ratio");
  if (g.bound == Goal::Bound::kMaxRatio && !(g.value > 0.0)) {
    throw FieldError(n["max_ratio"], field + ".max_ratio: must be > 0");
  }
  if (n["stat"]) {
    const std::string s = sim::yaml::text(n["stat"], field + ".stat");
    if (s == "worst") {
      g.stat = Goal::Stat::kWorst;
    } else if (s == "median") {
      g.stat = Goal::Stat::kMedian;
    } else {
      throw FieldError(n["stat"], field + ".stat: expected worst or median");
    }
  }
  if (n["scale"]) {
    g.has_scale = true;
    g.scale = sim::yaml::number(n["scale"], field + ".scale");
    if (!(g.scale > 0.0)) throw FieldError(n["scale"], field + ".scale: must be > 0");
  }
  return g;
}

std::vector<Goal> parse_goals(const YAML::Node& root, const char* key,
                              const std::vector<std::string>& known_scores) {
  std::vector<Goal> goals;
  sim::yaml::each(root, key, [&](const YAML::Node& n, const std::string& f) {
    goals.push_back(parse_goal(n, f, known_scores));
  });
  return goals;
}

std::string resolve(const std::string& base_dir, const std::string& file) {
  if (file.empty() || file.front() == '/' || base_dir.empty()) return file;
  return base_dir + "/" + file;
}

void parse_root(const YAML::Node& root, const std::string& base_dir, Suite* s) {
  if (!root.IsMap()) throw FieldError(root, "suite: expected a mapping at the top level");
  sim::yaml::check_keys(root, "suite",
                        {"name", "seeds", "particles", "mode", "noise_scales", "goals", "worlds"});
  if (root["name"]) s->name = sim::yaml::text(root["name"], "name");
  if (const YAML::Node n = root["seeds"]) {
    std::string err;
    if (n.IsSequence()) {
      s->seeds.clear();
      std::set<uint64_t> seen;
      for (size_t i = 0; i < n.size(); ++i) {
        const std::string f = "seeds[" + std::to_string(i) + "]";
        uint64_t v = 0;
        if (!parse_u64(sim::yaml::text(n[i], f), &v)) {
          throw FieldError(n[i], f + ": expected a seed (an integer >= 0)");
        }
        if (!seen.insert(v).second) throw FieldError(n[i], f + ": duplicate seed");
        s->seeds.push_back(v);
      }
    } else if (!parse_seed_list(sim::yaml::text(n, "seeds"), &s->seeds, &err)) {
      throw FieldError(n, "seeds: " + err);
    }
  }
  if (s->seeds.empty()) throw FieldError(root, "seeds: needs at least one seed");
  if (root["particles"]) {
    s->particles = sim::yaml::integer(root["particles"], "particles");
    if (s->particles < 1 || s->particles > 4194304) {
      throw FieldError(root["particles"], "particles: must be in [1, 4194304]");
    }
  }
  if (root["mode"]) {
    // The filter's `mode` setting, parsed (and its error worded) by the settings table.
    estimator::FilterConfig cfg;
    std::string err;
    if (!settings::apply("mode", sim::yaml::text(root["mode"], "mode"), "mode", &cfg, &err)) {
      throw FieldError(root["mode"], err);
    }
    s->mode = cfg.mode;
  }
  if (const YAML::Node n = root["noise_scales"]) {
    if (!n.IsSequence() || n.size() == 0) {
      throw FieldError(n, "noise_scales: expected a list of numbers > 0");
    }
    s->noise_scales.clear();
    for (size_t i = 0; i < n.size(); ++i) {
      const std::string f = "noise_scales[" + std::to_string(i) + "]";
      const double v = sim::yaml::number(n[i], f);
      if (!(v > 0.0 && v <= 100.0)) throw FieldError(n[i], f + ": must be in (0, 100]");
      if (std::find(s->noise_scales.begin(), s->noise_scales.end(), v) != s->noise_scales.end()) {
        throw FieldError(n[i], f + ": duplicate scale");
      }
      s->noise_scales.push_back(v);
    }
  }
  if (!root["worlds"]) throw FieldError(root, "worlds: needs at least one world");
  std::set<std::string> labels;
  sim::yaml::each(root, "worlds", [&](const YAML::Node& n, const std::string& f) {
    if (!n.IsMap()) throw FieldError(n, f + ": expected {world, simulator, goals}");
    sim::yaml::check_keys(n, f, {"world", "simulator", "goals"});
    if (!n["world"] || !n["simulator"]) throw FieldError(n, f + ": needs world and simulator");
    SuiteWorld w;
    const std::string sim_name = sim::yaml::text(n["simulator"], f + ".simulator");
    if (!parse_simulator(sim_name, &w.simulator)) {
      throw FieldError(n["simulator"], f + ".simulator: expected beam or features");
    }
    w.file = resolve(base_dir, sim::yaml::text(n["world"], f + ".world"));
    std::string err;
    if (!sim::load_world(w.file, &w.world, &err)) throw FieldError(n["world"], f + ": " + err);
    if (w.world.name.empty()) throw FieldError(n["world"], f + ": the world file has no name");
    w.label = w.world.name + "/" + simulator_name(w.simulator);
    if (!labels.insert(w.label).second) {
      throw FieldError(n, f + ": " + w.label + " is listed twice");
    }
    const std::vector<std::string> known = score_names(w.simulator);
    w.goals = parse_goals(root, "goals", known);
    const std::vector<Goal> own = parse_goals(n, "goals", known);
    w.goals.insert(w.goals.end(), own.begin(), own.end());
    s->worlds.push_back(std::move(w));
  });
  if (s->worlds.empty()) throw FieldError(root["worlds"], "worlds: needs at least one world");
}

}  // namespace

std::string Goal::describe() const {
  std::string s = score + (stat == Stat::kWorst ? " worst" : " median");
  switch (bound) {
    case Bound::kMax:
      s += " <= " + format_number(value);
      break;
    case Bound::kMin:
      s += " >= " + format_number(value);
      break;
    case Bound::kMaxRatio:
      s += " <= " + format_number(value) + " x its value at noise x1";
      break;
  }
  if (has_scale) s += " at noise x" + format_number(scale);
  return s;
}

bool parse_seed_list(const std::string& text, std::vector<uint64_t>* out, std::string* error) {
  constexpr uint64_t kMaxSeeds = 100000;
  std::vector<uint64_t> seeds;
  std::set<uint64_t> seen;
  for (const std::string& part : split_commas(text)) {
    const size_t dash = part.find('-');
    uint64_t a = 0, b = 0;
    bool ok = false;
    if (dash == std::string::npos) {
      ok = parse_u64(part, &a);
      b = a;
    } else {
      ok = parse_u64(trim(part.substr(0, dash)), &a) &&
           parse_u64(trim(part.substr(dash + 1)), &b) && a <= b;
    }
    if (!ok) {
      *error = "'" + part + "' is not a seed or a range A-B (A <= B) of seeds >= 0";
      return false;
    }
    if (b - a >= kMaxSeeds || seeds.size() + (b - a) >= kMaxSeeds) {
      *error = "more than " + std::to_string(kMaxSeeds) + " seeds";
      return false;
    }
    for (uint64_t v = a;; ++v) {
      if (!seen.insert(v).second) {
        *error = "seed " + std::to_string(v) + " is listed twice";
        return false;
      }
      seeds.push_back(v);
      if (v == b) break;
    }
  }
  *out = seeds;
  return true;
}

bool parse_scale_list(const std::string& text, std::vector<double>* out, std::string* error) {
  std::vector<double> scales;
  for (const std::string& part : split_commas(text)) {
    char* end = nullptr;
    const double v = std::strtod(part.c_str(), &end);
    if (part.empty() || *end != '\0' || !(v > 0.0 && v <= 100.0)) {
      *error = "'" + part + "' is not a noise scale in (0, 100]";
      return false;
    }
    if (std::find(scales.begin(), scales.end(), v) != scales.end()) {
      *error = "noise scale " + part + " is listed twice";
      return false;
    }
    scales.push_back(v);
  }
  *out = scales;
  return true;
}

bool parse_suite(const std::string& yaml_text, const std::string& name, const std::string& base_dir,
                 Suite* out, std::string* error) {
  Suite s;
  s.path = name;
  if (!sim::yaml::parse_document(
          yaml_text, name, [&](const YAML::Node& root) { parse_root(root, base_dir, &s); },
          error)) {
    return false;
  }
  if (s.name.empty()) s.name = name;
  *out = std::move(s);
  return true;
}

bool load_suite(const std::string& path, Suite* out, std::string* error) {
  std::string text;
  if (!sim::yaml::read_file(path, "suite file", &text, error)) return false;
  const size_t slash = path.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "." : path.substr(0, slash);
  return parse_suite(text, path, dir, out, error);
}

}  // namespace poleslam::suite
