#include "logio/tum.hpp"

#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace poleslam::logio {

TumWriter::TumWriter(std::ostream* out, uint64_t time_offset_us)
    : out_(out), offset_us_(time_offset_us) {}

void TumWriter::comment(const std::string& text) {
  std::string t = text;
  for (char& c : t) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  *out_ << "# " << t << '\n';
}

void TumWriter::pose(const TumPose& p) {
  const uint64_t t = p.stamp_us + offset_us_;
  // Half-angle quaternion about z; (qz, qw) and (-qz, -qw) are the same rotation, and the
  // half angle of a heading in (-pi, pi] keeps qw >= 0.
  const double half = 0.5 * p.theta_rad;
  char buf[192];
  std::snprintf(buf, sizeof buf, "%" PRIu64 ".%06" PRIu64 " %.6f %.6f 0 0 0 %.9f %.9f\n",
                t / 1000000, t % 1000000, p.x_m, p.y_m, std::sin(half), std::cos(half));
  *out_ << buf;
}

bool TumWriter::ok() const {
  return static_cast<bool>(*out_);
}

bool write_tum_file(const std::string& path, const std::vector<TumPose>& poses,
                    uint64_t time_offset_us, const std::string& comment, std::string* error) {
  std::ofstream f(path);
  if (!f) {
    *error = path + ": cannot write";
    return false;
  }
  TumWriter w(&f, time_offset_us);
  if (!comment.empty()) w.comment(comment);
  w.comment("t x y z qx qy qz qw (TUM format; planar: z = 0, rotation about z)");
  for (const TumPose& p : poses) w.pose(p);
  f.flush();
  if (!w.ok()) {
    *error = path + ": write failed";
    return false;
  }
  return true;
}

bool read_tum(std::istream* in, const std::string& name, std::vector<TumLine>* out,
              std::string* error) {
  out->clear();
  std::string text;
  int64_t line = 0;
  while (std::getline(*in, text)) {
    ++line;
    const size_t first = text.find_first_not_of(" \t\r");
    if (first == std::string::npos || text[first] == '#') continue;
    std::istringstream fields(text);
    double v[8];
    int n = 0;
    std::string f;
    while (fields >> f) {
      char* end = nullptr;
      const double d = std::strtod(f.c_str(), &end);
      if (n == 8 || end == f.c_str() || *end != '\0' || !std::isfinite(d)) {
        *error = name + ":" + std::to_string(line) + ": expected 8 finite numbers";
        return false;
      }
      v[n++] = d;
    }
    if (n != 8) {
      *error = name + ":" + std::to_string(line) + ": expected 8 finite numbers, got " +
               std::to_string(n);
      return false;
    }
    out->push_back(TumLine{v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7]});
  }
  return true;
}

double tum_yaw_rad(const TumLine& l) {
  return std::atan2(2.0 * (l.qw * l.qz + l.qx * l.qy), 1.0 - 2.0 * (l.qy * l.qy + l.qz * l.qz));
}

}  // namespace poleslam::logio
