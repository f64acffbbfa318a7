// World files (YAML, docs/simulator.md) -> WorldConfig. yaml-cpp throws; yaml::parse_document
// turns every exception into a message naming the file, line and field.
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <set>
#include <stdexcept>

#include "sim/simulator.hpp"
#include "sim/worlds_embedded.hpp"
#include "sim/yaml_fields.hpp"

namespace poleslam::sim {
namespace {

using yaml::check_keys;
using yaml::each;
using yaml::FieldError;

Vec2 point(const YAML::Node& n, const std::string& field) {
  if (!n.IsSequence() || n.size() != 2) throw FieldError(n, field + ": expected [x, y]");
  return Vec2{yaml::number(n[0], field + ".x"), yaml::number(n[1], field + ".y")};
}

void parse_robot(const YAML::Node& n, RobotConfig* r) {
  if (!n) return;
  if (!n.IsMap()) throw FieldError(n, "robot: expected a mapping");
  struct F {
    const char* key;
    double* dst;
  } fields[] = {{"wheel_radius_m", &r->wheel_radius_m},
                {"track_width_m", &r->track_width_m},
                {"max_speed_mps", &r->max_speed_mps},
                {"max_yaw_rate_radps", &r->max_yaw_rate_radps},
                {"max_accel_mps2", &r->max_accel_mps2},
                {"max_yaw_accel_radps2", &r->max_yaw_accel_radps2},
                {"lookahead_m", &r->lookahead_m},
                {"control_period_s", &r->control_period_s},
                {"encoder_counts_per_rev", &r->encoder_counts_per_rev},
                {"slip_sigma_rel", &r->slip_sigma_rel},
                {"wheel_radius_error_rel", &r->wheel_radius_error_rel},
                {"wheel_radius_diff_rel", &r->wheel_radius_diff_rel}};
  std::set<std::string> allowed;
  for (const F& f : fields) {
    allowed.insert(f.key);
    if (n[f.key]) *f.dst = yaml::number(n[f.key], std::string("robot.") + f.key);
  }
  check_keys(n, "robot", allowed);
}

void parse_lidar(const YAML::Node& n, LidarConfig* l) {
  if (!n) return;
  if (!n.IsMap()) throw FieldError(n, "lidar: expected a mapping");
  struct F {
    const char* key;
    double* dst;
    double scale;
  } fields[] = {{"mount_x_m", &l->mount_x_m, 1.0},
                {"mount_y_m", &l->mount_y_m, 1.0},
                {"mount_yaw_rad", &l->mount_yaw_rad, 1.0},
                {"fov_rad", &l->fov_rad, 1.0},
                {"fov_deg", &l->fov_rad, units::kDegToRad},
                {"step_rad", &l->step_rad, 1.0},
                {"step_deg", &l->step_rad, units::kDegToRad},
                {"max_range_m", &l->max_range_m, 1.0},
                {"resolution_m", &l->resolution_m, 1.0},
                {"range_sigma_m", &l->range_sigma_m, 1.0},
                {"scan_period_s", &l->scan_period_s, 1.0},
                {"false_reflective_prob", &l->false_reflective_prob, 1.0},
                {"dropout_prob", &l->dropout_prob, 1.0}};
  std::set<std::string> allowed;
  for (const F& f : fields) {
    allowed.insert(f.key);
    if (n[f.key]) *f.dst = f.scale * yaml::number(n[f.key], std::string("lidar.") + f.key);
  }
  check_keys(n, "lidar", allowed);
}

void parse_features(const YAML::Node& n, FeatureSensorConfig* f) {
  if (!n) return;
  if (!n.IsMap()) throw FieldError(n, "features: expected a mapping");
  struct F {
    const char* key;
    double* dst;
  } fields[] = {{"sigma_range_m", &f->sigma_range_m},
                {"sigma_bearing_rad", &f->sigma_bearing_rad},
                {"miss_prob", &f->miss_prob},
                {"clutter_per_scan", &f->clutter_per_scan},
                {"min_range_m", &f->min_range_m}};
  std::set<std::string> allowed{"occlusion"};
  for (const F& x : fields) {
    allowed.insert(x.key);
    if (n[x.key]) *x.dst = yaml::number(n[x.key], std::string("features.") + x.key);
  }
  if (n["occlusion"]) f->occlusion = yaml::boolean(n["occlusion"], "features.occlusion");
  check_keys(n, "features", allowed);
}

void parse_gyro(const YAML::Node& n, GyroConfig* g) {
  if (!n) return;
  if (!n.IsMap()) throw FieldError(n, "gyro: expected a mapping");
  g->enabled = true;  // the section says the robot has one
  struct F {
    const char* key;
    double* dst;
  } fields[] = {{"rate_sigma_radps", &g->rate_sigma_radps},
                {"bias_radps", &g->bias_radps},
                {"bias_walk_radps_per_sqrt_s", &g->bias_walk_radps_per_sqrt_s},
                {"scale_error_rel", &g->scale_error_rel}};
  std::set<std::string> allowed{"enabled"};
  for (const F& x : fields) {
    allowed.insert(x.key);
    if (n[x.key]) *x.dst = yaml::number(n[x.key], std::string("gyro.") + x.key);
  }
  if (n["enabled"]) g->enabled = yaml::boolean(n["enabled"], "gyro.enabled");
  check_keys(n, "gyro", allowed);
}

void parse_root(const YAML::Node& root, WorldConfig* w) {
  if (!root.IsMap()) throw FieldError(root, "world: expected a mapping at the top level");
  check_keys(root, "world",
             {"name", "closed", "laps", "start_theta_rad", "robot", "lidar", "features", "gyro",
              "walls", "poles", "walkers", "path"});
  if (root["name"]) w->name = root["name"].Scalar();
  if (root["closed"]) w->closed = yaml::boolean(root["closed"], "closed");
  if (root["laps"]) w->laps = yaml::integer(root["laps"], "laps");
  if (root["start_theta_rad"])
    w->start_theta_rad = yaml::number(root["start_theta_rad"], "start_theta_rad");
  parse_robot(root["robot"], &w->robot);
  parse_lidar(root["lidar"], &w->lidar);
  parse_features(root["features"], &w->features);
  parse_gyro(root["gyro"], &w->gyro);
  each(root, "walls", [&](const YAML::Node& n, const std::string& f) {
    Wall wall;
    if (n.IsSequence()) {
      if (n.size() != 4) throw FieldError(n, f + ": expected [x1, y1, x2, y2]");
      wall.a = Vec2{yaml::number(n[0], f), yaml::number(n[1], f)};
      wall.b = Vec2{yaml::number(n[2], f), yaml::number(n[3], f)};
    } else if (n.IsMap()) {
      check_keys(n, f, {"a", "b", "reflective"});
      if (!n["a"] || !n["b"]) throw FieldError(n, f + ": needs a and b");
      wall.a = point(n["a"], f + ".a");
      wall.b = point(n["b"], f + ".b");
      if (n["reflective"]) wall.reflective = yaml::boolean(n["reflective"], f + ".reflective");
    } else {
      throw FieldError(n, f + ": expected [x1, y1, x2, y2] or {a, b, reflective}");
    }
    w->walls.push_back(wall);
  });
  std::set<int32_t> ids;
  each(root, "poles", [&](const YAML::Node& n, const std::string& f) {
    Pole p;
    p.id = static_cast<int32_t>(w->poles.size()) + 1;
    if (n.IsSequence()) {
      p.centre = point(n, f);
    } else if (n.IsMap()) {
      check_keys(n, f, {"id", "x", "y", "radius_m"});
      if (!n["x"] || !n["y"]) throw FieldError(n, f + ": needs x and y");
      if (n["id"]) p.id = yaml::integer(n["id"], f + ".id");
      p.centre = Vec2{yaml::number(n["x"], f + ".x"), yaml::number(n["y"], f + ".y")};
      if (n["radius_m"]) p.radius_m = yaml::number(n["radius_m"], f + ".radius_m");
    } else {
      throw FieldError(n, f + ": expected [x, y] or {id, x, y, radius_m}");
    }
    if (!(p.radius_m > 0.0)) throw FieldError(n, f + ".radius_m: must be > 0");
    if (!ids.insert(p.id).second) throw FieldError(n, f + ": duplicate id " + std::to_string(p.id));
    w->poles.push_back(p);
  });
  each(root, "walkers", [&](const YAML::Node& n, const std::string& f) {
    if (!n.IsMap()) throw FieldError(n, f + ": expected {a, b, speed_mps, radius_m, phase_s}");
    check_keys(n, f, {"a", "b", "speed_mps", "radius_m", "phase_s"});
    if (!n["a"] || !n["b"]) throw FieldError(n, f + ": needs a and b");
    Walker k;
    k.a = point(n["a"], f + ".a");
    k.b = point(n["b"], f + ".b");
    if (n["speed_mps"]) k.speed_mps = yaml::number(n["speed_mps"], f + ".speed_mps");
    if (n["radius_m"]) k.radius_m = yaml::number(n["radius_m"], f + ".radius_m");
    if (n["phase_s"]) k.phase_s = yaml::number(n["phase_s"], f + ".phase_s");
    w->walkers.push_back(k);
  });
  each(root, "path",
       [&](const YAML::Node& n, const std::string& f) { w->path.push_back(point(n, f)); });
}

bool parse_impl(const std::string& text, const std::string& name, WorldConfig* out,
                std::string* error) {
  WorldConfig w;
  if (!yaml::parse_document(
          text, name, [&](const YAML::Node& root) { parse_root(root, &w); }, error)) {
    return false;
  }
  std::string why;
  if (!validate_world(w, &why)) {
    if (error) *error = name + ": " + why;
    return false;
  }
  if (out) *out = w;
  return true;
}

}  // namespace

bool parse_world(const std::string& yaml_text, const std::string& name, WorldConfig* out,
                 std::string* error) {
  return parse_impl(yaml_text, name, out, error);
}

bool load_world(const std::string& path, WorldConfig* out, std::string* error) {
  std::string text;
  return yaml::read_file(path, "world file", &text, error) && parse_impl(text, path, out, error);
}

WorldConfig default_world() {
  WorldConfig w;
  std::string error;
  // The embedded text is the shipped lab_hall.yaml; a test proves it parses.
  if (!parse_impl(embedded::kLabHallYaml, "lab_hall.yaml (embedded)", &w, &error)) return {};
  return w;
}

}  // namespace poleslam::sim
