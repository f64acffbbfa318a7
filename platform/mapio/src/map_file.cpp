#include "mapio/map_file.hpp"

#include <zlib.h>

#include <cerrno>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <set>

#include "platform/atomic_file.hpp"

namespace poleslam::mapio {

namespace {

constexpr const char* kMagic = "poleslam-map";

// Shortest decimal that reads back to exactly `v` (%.17g always does; most values need fewer).
std::string number(double v) {
  char buf[40];
  for (int p = 1; p <= 17; ++p) {
    std::snprintf(buf, sizeof buf, "%.*g", p, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

bool is_word(const std::string& s) {
  return s.find_first_of(",\r\n") == std::string::npos;
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> f;
  size_t from = 0;
  for (;;) {
    const size_t c = line.find(',', from);
    f.push_back(line.substr(from, c == std::string::npos ? std::string::npos : c - from));
    if (c == std::string::npos) break;
    from = c + 1;
  }
  return f;
}

bool parse_double(const std::string& s, double* out) {
  if (s.empty()) return false;
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (*end != '\0' || errno == ERANGE || !std::isfinite(v)) return false;
  *out = v;
  return true;
}

bool parse_int(const std::string& s, int64_t lo, int64_t hi, int64_t* out) {
  if (s.empty()) return false;
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(s.c_str(), &end, 10);
  if (*end != '\0' || errno == ERANGE || v < lo || v > hi) return false;
  *out = v;
  return true;
}

bool parse_u64(const std::string& s, uint64_t* out) {
  if (s.empty() || s[0] == '-' || s[0] == '+') return false;
  errno = 0;
  char* end = nullptr;
  const unsigned long long v = std::strtoull(s.c_str(), &end, 10);
  if (*end != '\0' || errno == ERANGE) return false;
  *out = v;
  return true;
}

/// A 2x2 covariance: non-negative variances and |cov_xy| <= sqrt(xx yy) (with rounding slack).
bool valid_cov(double xx, double xy, double yy) {
  return xx >= 0.0 && yy >= 0.0 && xy * xy <= xx * yy * (1.0 + 1e-6) + 1e-30;
}

/// A map's ids must be unique: the known ids when every pole has a distinct one (data sets with
/// ids), else each pole's index.
void unique_ids(std::vector<MapPole>* poles) {
  std::set<int32_t> known;
  for (const MapPole& p : *poles) {
    if (p.id < 0 || !known.insert(p.id).second) {
      for (size_t i = 0; i < poles->size(); ++i) (*poles)[i].id = static_cast<int32_t>(i);
      return;
    }
  }
}

/// A pole of the filter's map (estimator::MapLandmark or SiteLandmark: the same fields).
template <typename Landmark>
MapPole pole_of(const Landmark& l) {
  MapPole p;
  p.id = l.id;
  p.x_m = l.x_m;
  p.y_m = l.y_m;
  p.cov_xx_m2 = l.cov_xx;
  p.cov_xy_m2 = l.cov_xy;
  p.cov_yy_m2 = l.cov_yy;
  p.seen_count = l.seen_count;
  return p;
}

}  // namespace

uint32_t map_crc32(const char* data, size_t len) {
  uLong crc = crc32(0L, Z_NULL, 0);
  while (len > 0) {
    // zlib takes uInt lengths: feed large inputs in pieces.
    const uInt n = len > (1u << 30) ? (1u << 30) : static_cast<uInt>(len);
    crc = crc32(crc, reinterpret_cast<const Bytef*>(data), n);
    data += n;
    len -= n;
  }
  return static_cast<uint32_t>(crc);
}

PoleMap map_from_estimate(const estimator::Estimate& e, const char* source, const char* mode) {
  PoleMap m;
  m.stamp_us = e.stamp_us;
  m.source = source != nullptr ? source : "";
  m.mode = mode != nullptr ? mode : "";
  m.pose.valid = true;
  m.pose.x_m = e.pose.x_m;
  m.pose.y_m = e.pose.y_m;
  m.pose.theta_rad = e.pose.theta_rad;
  const int32_t n = e.landmark_count < 0                          ? 0
                    : e.landmark_count > estimator::kMaxLandmarks ? estimator::kMaxLandmarks
                                                                  : e.landmark_count;
  m.poles.reserve(static_cast<size_t>(n));
  for (int32_t i = 0; i < n; ++i) m.poles.push_back(pole_of(e.map[i]));
  unique_ids(&m.poles);
  return m;
}

PoleMap map_from_filter(const estimator::Filter& filter, const char* source) {
  const estimator::Estimate& e = filter.estimate();
  const char* mode = filter.config().mode == estimator::Mode::kThesis ? "thesis" : "fastslam1";
  PoleMap m = map_from_estimate(e, source, mode);
  const estimator::SiteMap& site = filter.site_map();
  if (site.count() == 0) return m;
  m.poles.clear();
  m.poles.reserve(static_cast<size_t>(site.count()));
  for (int32_t i = 0; i < site.count(); ++i) m.poles.push_back(pole_of(site.at(i)));
  unique_ids(&m.poles);
  return m;
}

std::vector<estimator::SiteLandmark> site_landmarks(const PoleMap& map) {
  std::vector<estimator::SiteLandmark> out;
  out.reserve(map.poles.size());
  for (const MapPole& p : map.poles) {
    estimator::SiteLandmark l;
    l.x_m = static_cast<float>(p.x_m);
    l.y_m = static_cast<float>(p.y_m);
    l.cov_xx = static_cast<float>(p.cov_xx_m2);
    l.cov_xy = static_cast<float>(p.cov_xy_m2);
    l.cov_yy = static_cast<float>(p.cov_yy_m2);
    l.seen_count = p.seen_count;
    l.id = p.id;
    out.push_back(l);
  }
  return out;
}

bool encode_map(const PoleMap& map, std::string* text, std::string* error) {
  if (map.poles.size() > static_cast<size_t>(kMaxMapPoles)) {
    *error = "map: " + std::to_string(map.poles.size()) + " poles, at most " +
             std::to_string(kMaxMapPoles);
    return false;
  }
  if (!is_word(map.source) || !is_word(map.mode)) {
    *error = "map: source/mode must not contain ',' or a line break";
    return false;
  }
  std::string t;
  t.reserve(128 + map.poles.size() * 64);
  t += std::string(kMagic) + "," + std::to_string(kMapFormatVersion) + "\n";
  t += "source," + map.source + "\n";
  t += "mode," + map.mode + "\n";
  t += "stamp_us," + std::to_string(map.stamp_us) + "\n";
  for (const auto& kv : map.meta) {
    if (kv.first.empty() || !is_word(kv.first) ||
        kv.second.find_first_of("\r\n") != std::string::npos) {
      *error = "map: meta key '" + kv.first + "': empty, or ',' / line break in the key or value";
      return false;
    }
    t += "meta," + kv.first + "," + kv.second + "\n";
  }
  if (map.pose.valid) {
    if (!std::isfinite(map.pose.x_m) || !std::isfinite(map.pose.y_m) ||
        !std::isfinite(map.pose.theta_rad)) {
      *error = "map: the saved pose is not finite";
      return false;
    }
    t += "pose," + number(map.pose.x_m) + "," + number(map.pose.y_m) + "," +
         number(map.pose.theta_rad) + "\n";
  }
  for (size_t i = 0; i < map.poles.size(); ++i) {
    const MapPole& p = map.poles[i];
    const double v[] = {p.x_m, p.y_m, p.cov_xx_m2, p.cov_xy_m2, p.cov_yy_m2};
    for (double x : v) {
      if (!std::isfinite(x)) {
        *error = "map: pole " + std::to_string(i) + " has a non-finite value";
        return false;
      }
    }
    if (p.id < -1 || p.seen_count < 0 || !valid_cov(p.cov_xx_m2, p.cov_xy_m2, p.cov_yy_m2)) {
      *error = "map: pole " + std::to_string(i) +
               ": id below -1, negative seen count or not a covariance";
      return false;
    }
    t += "pole," + std::to_string(p.id) + "," + number(p.x_m) + "," + number(p.y_m) + "," +
         number(p.cov_xx_m2) + "," + number(p.cov_xy_m2) + "," + number(p.cov_yy_m2) + "," +
         std::to_string(p.seen_count) + "\n";
  }
  char end[64];
  std::snprintf(end, sizeof end, "end,%zu,crc32=%08" PRIx32 "\n", map.poles.size(),
                map_crc32(t.data(), t.size()));
  t += end;
  *text = std::move(t);
  return true;
}

bool decode_map(const std::string& text, const std::string& name, PoleMap* out,
                std::string* error) {
  PoleMap m;
  const auto fail = [&](size_t line, const std::string& msg) {
    *error = name + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": " + msg;
    return false;
  };
  if (text.empty()) return fail(0, "empty file (not a map)");
  if (text.find('\0') != std::string::npos) return fail(0, "NUL byte (not a text map file)");
  size_t pos = 0, line_no = 0;
  bool have_end = false, have_source = false, have_mode = false, have_stamp = false;
  std::set<int32_t> ids;
  while (pos < text.size()) {
    const size_t nl = text.find('\n', pos);
    if (nl == std::string::npos) {
      return fail(line_no + 1, "last line has no line break: the file is cut short");
    }
    const std::string line = text.substr(pos, nl - pos);
    const size_t line_start = pos;
    pos = nl + 1;
    ++line_no;
    if (have_end) return fail(line_no, "text after the end line");
    if (line_no == 1) {
      const std::vector<std::string> f = split(line);
      int64_t v = 0;
      if (f.size() != 2 || f[0] != kMagic || !parse_int(f[1], 1, 1000000, &v)) {
        return fail(1, "not a PoleSLAM map (expected 'poleslam-map,VERSION')");
      }
      if (v != kMapFormatVersion) {
        return fail(1, "map format version " + f[1] + " is not supported (this build reads " +
                           std::to_string(kMapFormatVersion) + ")");
      }
      continue;
    }
    if (!line.empty() && line[0] == '#') continue;
    if (line.empty()) return fail(line_no, "empty line");
    if (!line.empty() && line.back() == '\r') return fail(line_no, "carriage return in the line");
    const std::vector<std::string> f = split(line);
    const std::string& type = f[0];
    const auto want = [&](size_t n, const char* layout) {
      if (f.size() == n) return true;
      fail(line_no, type + ": expected " + std::to_string(n) + " fields (" + layout + "), got " +
                        std::to_string(f.size()));
      return false;
    };
    if (type == "source" || type == "mode") {
      bool& seen = type == "source" ? have_source : have_mode;
      if (seen) return fail(line_no, type + " given twice");
      if (!want(2, "KEY,WORD")) return false;
      seen = true;
      (type == "source" ? m.source : m.mode) = f[1];
    } else if (type == "stamp_us") {
      if (have_stamp) return fail(line_no, "stamp_us given twice");
      if (!want(2, "stamp_us,MICROSECONDS")) return false;
      if (!parse_u64(f[1], &m.stamp_us)) return fail(line_no, "stamp_us: not an unsigned integer");
      have_stamp = true;
    } else if (type == "meta") {
      if (f.size() < 3 || f[1].empty()) return fail(line_no, "meta: expected meta,KEY,VALUE");
      m.meta.emplace_back(f[1], line.substr(f[0].size() + f[1].size() + 2));
    } else if (type == "pose") {
      if (m.pose.valid) return fail(line_no, "pose given twice");
      if (!want(4, "pose,x_m,y_m,theta_rad")) return false;
      if (!parse_double(f[1], &m.pose.x_m) || !parse_double(f[2], &m.pose.y_m) ||
          !parse_double(f[3], &m.pose.theta_rad)) {
        return fail(line_no, "pose: a value is not a finite number");
      }
      m.pose.valid = true;
    } else if (type == "pole") {
      if (!want(8, "pole,id,x_m,y_m,cov_xx_m2,cov_xy_m2,cov_yy_m2,seen_count")) return false;
      if (m.poles.size() >= static_cast<size_t>(kMaxMapPoles)) {
        return fail(line_no, "more than " + std::to_string(kMaxMapPoles) + " poles");
      }
      MapPole p;
      int64_t id = 0, seen = 0;
      if (!parse_int(f[1], -1, INT32_MAX, &id))
        return fail(line_no, "pole: id is not an integer >= -1");
      if (!parse_double(f[2], &p.x_m) || !parse_double(f[3], &p.y_m) ||
          !parse_double(f[4], &p.cov_xx_m2) || !parse_double(f[5], &p.cov_xy_m2) ||
          !parse_double(f[6], &p.cov_yy_m2)) {
        return fail(line_no, "pole: a value is not a finite number");
      }
      if (!parse_int(f[7], 0, INT32_MAX, &seen)) {
        return fail(line_no, "pole: seen_count is not an integer >= 0");
      }
      if (!valid_cov(p.cov_xx_m2, p.cov_xy_m2, p.cov_yy_m2)) {
        return fail(line_no, "pole: the covariance is not positive semi-definite");
      }
      p.id = static_cast<int32_t>(id);
      p.seen_count = static_cast<int32_t>(seen);
      if (p.id >= 0 && !ids.insert(p.id).second) {
        return fail(line_no, "pole: id " + f[1] + " given twice");
      }
      m.poles.push_back(p);
    } else if (type == "end") {
      if (!want(3, "end,POLE_COUNT,crc32=HEX")) return false;
      int64_t n = 0;
      if (!parse_int(f[1], 0, kMaxMapPoles, &n)) return fail(line_no, "end: bad pole count");
      if (static_cast<size_t>(n) != m.poles.size()) {
        return fail(line_no, "end: " + f[1] + " poles announced, " +
                                 std::to_string(m.poles.size()) + " read (lines lost)");
      }
      if (f[2].size() != 14 || f[2].compare(0, 6, "crc32=") != 0) {
        return fail(line_no, "end: expected crc32= and 8 hex digits");
      }
      char* e = nullptr;
      const unsigned long want_crc = std::strtoul(f[2].c_str() + 6, &e, 16);
      if (*e != '\0') return fail(line_no, "end: expected crc32= and 8 hex digits");
      const uint32_t got = map_crc32(text.data(), line_start);
      if (got != static_cast<uint32_t>(want_crc)) {
        char msg[128];
        std::snprintf(msg, sizeof msg,
                      "checksum mismatch (file says %08lx, contents give %08" PRIx32
                      "): the map was changed or damaged",
                      want_crc, got);
        return fail(line_no, msg);
      }
      have_end = true;
    } else {
      return fail(line_no, "unknown record '" + type + "'");
    }
  }
  if (!have_end) return fail(line_no, "no end line: the file is incomplete");
  *out = std::move(m);
  return true;
}

bool save_map_file(const std::string& path, const PoleMap& map, std::string* error) {
  std::string text;
  if (!encode_map(map, &text, error)) return false;
  int err = 0;
  const char* what = "";
  const hal::Status s =
      platform::write_file_atomically(path, text.data(), text.size(), &err, &what);
  if (s != hal::Status::kOk) {
    *error = "map file '" + path + "': " +
             (s == hal::Status::kIoError ? std::string(what) + ": " + std::strerror(err)
                                         : hal::to_string(s));
    return false;
  }
  return true;
}

LoadStatus load_map_file(const std::string& path, PoleMap* map, std::string* error) {
  std::string text;
  int err = 0;
  const hal::Status s = platform::read_file(path, kMaxMapFileBytes, &text, &err);
  switch (s) {
    case hal::Status::kOk:
      return decode_map(text, path, map, error) ? LoadStatus::kOk : LoadStatus::kCorrupt;
    case hal::Status::kDisconnected:
      *error = "map file '" + path + "': no such file";
      return LoadStatus::kMissing;
    case hal::Status::kOverflow:
      *error = "map file '" + path + "': larger than " + std::to_string(kMaxMapFileBytes >> 20) +
               " MiB (not a map)";
      return LoadStatus::kIoError;
    default:
      *error = "map file '" + path + "': " + std::strerror(err);
      return LoadStatus::kIoError;
  }
}

}  // namespace poleslam::mapio
