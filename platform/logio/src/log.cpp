// The text log: parsing is strict (every malformed line is an error naming file and line) so
// that data from other people fails loudly instead of feeding the filter garbage.
#include "logio/log.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <map>
#include <string>
#include <vector>

namespace poleslam::logio {

uint64_t seconds_to_us(double t_s) {
  if (!(t_s >= 0.0)) return 0;
  const double us = std::round(t_s * 1e6);
  if (us >= 1.8e19) return std::numeric_limits<uint64_t>::max();
  return static_cast<uint64_t>(us);
}

double us_to_seconds(uint64_t t_us) {
  return static_cast<double>(t_us) * 1e-6;
}

namespace {

constexpr uint64_t kNoTime = std::numeric_limits<uint64_t>::max();

std::string trim(const std::string& s) {
  size_t a = 0, b = s.size();
  while (a < b && (s[a] == ' ' || s[a] == '\t')) ++a;
  while (b > a && (s[b - 1] == ' ' || s[b - 1] == '\t')) --b;
  return s.substr(a, b - a);
}

/// A parsed line before grouping.
struct Line {
  RecordType type = RecordType::kOdom;
  bool is_obs = false;
  int64_t line = 0;
  uint64_t t_us = 0;
  double t_s = 0.0;
  double v[4] = {0, 0, 0, 0};
  int32_t id = -1;
  std::string name, value;
  const estimator::Setting* setting = nullptr;  // param lines
};

}  // namespace

struct LogReader::Impl {
  std::ifstream file;
  std::istream* in = nullptr;
  std::string name;
  ReaderOptions options;
  ReaderStats stats;
  bool failed = false;
  bool eof = false;
  std::string error;

  bool have_held = false;
  Line held;

  bool group_open = false;
  Record group;

  uint64_t last_t = kNoTime;       // any timed record
  uint64_t last_motion = kNoTime;  // odom / twist
  uint64_t last_gyro = kNoTime;
  uint64_t last_truth = kNoTime;
  uint64_t last_scan = kNoTime;
  std::map<std::string, int64_t> param_lines;  // setting name -> line that set it

  bool fail(int64_t line, const std::string& msg) {
    failed = true;
    error = name + ":" + std::to_string(line) + ": " + msg;
    return false;
  }

  bool parse_number(const std::string& field, const char* what, int64_t line, double* out) {
    const std::string f = trim(field);
    if (f.empty()) return fail(line, std::string("empty field '") + what + "'");
    errno = 0;
    char* end = nullptr;
    const double d = std::strtod(f.c_str(), &end);
    if (end == f.c_str() || *end != '\0')
      return fail(line, std::string("field '") + what + "': '" + f + "' is not a number");
    if (!std::isfinite(d))
      return fail(line, std::string("field '") + what + "': '" + f + "' is not finite");
    *out = d;
    return true;
  }

  bool parse_int(const std::string& field, const char* what, int64_t line, int32_t* out) {
    const std::string f = trim(field);
    if (f.empty()) return fail(line, std::string("empty field '") + what + "'");
    errno = 0;
    char* end = nullptr;
    const long long v = std::strtoll(f.c_str(), &end, 10);
    if (end == f.c_str() || *end != '\0' || errno == ERANGE)
      return fail(line, std::string("field '") + what + "': '" + f + "' is not an integer");
    if (v < 0 || v > std::numeric_limits<int32_t>::max())
      return fail(line, std::string("field '") + what + "': " + f + " out of range (0..2^31-1)");
    *out = static_cast<int32_t>(v);
    return true;
  }

  bool parse_time(const std::string& field, int64_t line, Line* out) {
    if (!parse_number(field, "t", line, &out->t_s)) return false;
    if (out->t_s < 0.0) return fail(line, "time t must be >= 0");
    if (out->t_s > 1.8e13) return fail(line, "time t is too large");
    out->t_us = seconds_to_us(out->t_s);
    if (last_t != kNoTime && out->t_us < last_t)
      return fail(line, "time goes backwards (" + trim(field) + " s after " +
                            std::to_string(us_to_seconds(last_t)) + " s)");
    last_t = out->t_us;
    return true;
  }

  /// Reads and parses the next non-blank, non-comment line. false at EOF (eof set) or error.
  bool read_line(Line* out) {
    std::string raw;
    while (true) {
      if (!std::getline(*in, raw)) {
        if (in->bad()) return fail(stats.lines, "read error");
        eof = true;
        return false;
      }
      ++stats.lines;
      if (!raw.empty() && raw.back() == '\r') raw.pop_back();
      const std::string t = trim(raw);
      if (t.empty()) continue;
      if (t[0] == '#') {
        ++stats.comments;
        continue;
      }
      if (raw.find('\0') != std::string::npos) return fail(stats.lines, "NUL byte in line");
      break;
    }
    const int64_t ln = stats.lines;
    std::vector<std::string> f;
    size_t start = 0;
    while (true) {
      const size_t c = raw.find(',', start);
      if (c == std::string::npos) {
        f.push_back(raw.substr(start));
        break;
      }
      f.push_back(raw.substr(start, c - start));
      start = c + 1;
    }
    const std::string kind = trim(f[0]);
    Line& L = *out;
    L = Line{};
    L.line = ln;
    auto count = [&](size_t n, const char* layout) {
      if (f.size() == n) return true;
      return fail(ln, kind + ": expected " + std::to_string(n) + " fields (" + layout + "), got " +
                          std::to_string(f.size()));
    };
    if (kind == "odom") {
      L.type = RecordType::kOdom;
      return count(4, "odom,t,left_rad,right_rad") && parse_time(f[1], ln, &L) &&
             parse_number(f[2], "left_rad", ln, &L.v[0]) &&
             parse_number(f[3], "right_rad", ln, &L.v[1]);
    }
    if (kind == "twist") {
      L.type = RecordType::kTwist;
      return count(4, "twist,t,v_mps,omega_radps") && parse_time(f[1], ln, &L) &&
             parse_number(f[2], "v_mps", ln, &L.v[0]) &&
             parse_number(f[3], "omega_radps", ln, &L.v[1]);
    }
    if (kind == "gyro") {
      L.type = RecordType::kGyro;
      return count(3, "gyro,t,omega_radps") && parse_time(f[1], ln, &L) &&
             parse_number(f[2], "omega_radps", ln, &L.v[0]);
    }
    if (kind == "obs") {
      L.type = RecordType::kScan;
      L.is_obs = true;
      if (f.size() != 4 && f.size() != 5)
        return fail(ln, "obs: expected 4 or 5 fields (obs,t,range_m,bearing_rad[,id]), got " +
                            std::to_string(f.size()));
      if (!parse_time(f[1], ln, &L) || !parse_number(f[2], "range_m", ln, &L.v[0]) ||
          !parse_number(f[3], "bearing_rad", ln, &L.v[1]))
        return false;
      if (!(L.v[0] > 0.0)) return fail(ln, "obs: range_m must be > 0");
      if (std::fabs(L.v[1]) > 10.0) return fail(ln, "obs: |bearing_rad| > 10 (degrees logged?)");
      if (f.size() == 5 && !parse_int(f[4], "id", ln, &L.id)) return false;
      return true;
    }
    if (kind == "scan") {
      L.type = RecordType::kScan;
      if (!count(3, "scan,t,0") || !parse_time(f[1], ln, &L)) return false;
      if (trim(f[2]) != "0")
        return fail(ln, "scan: only the empty-scan marker 'scan,t,0' exists (got count '" +
                            trim(f[2]) + "')");
      return true;
    }
    if (kind == "truth") {
      L.type = RecordType::kTruth;
      return count(5, "truth,t,x_m,y_m,theta_rad") && parse_time(f[1], ln, &L) &&
             parse_number(f[2], "x_m", ln, &L.v[0]) && parse_number(f[3], "y_m", ln, &L.v[1]) &&
             parse_number(f[4], "theta_rad", ln, &L.v[2]);
    }
    if (kind == "landmark") {
      L.type = RecordType::kLandmark;
      return count(4, "landmark,id,x_m,y_m") && parse_int(f[1], "id", ln, &L.id) &&
             parse_number(f[2], "x_m", ln, &L.v[0]) && parse_number(f[3], "y_m", ln, &L.v[1]);
    }
    if (kind == "param" || kind == "meta") {
      const bool is_param = kind == "param";
      L.type = is_param ? RecordType::kParam : RecordType::kMeta;
      if (f.size() < 3) return fail(ln, kind + ": expected " + kind + ",name,value");
      L.name = trim(f[1]);
      if (L.name.empty()) return fail(ln, kind + ": empty name");
      const size_t second = raw.find(',', raw.find(',') + 1);
      L.value = trim(raw.substr(second + 1));
      return is_param ? check_param(L) : true;
    }
    return fail(ln, "unknown record type '" + kind +
                        "' (expected odom, twist, gyro, obs, scan, truth, landmark, param, meta)");
  }

  /// A param line must name a setting with a valid value, once: a log is no weaker than --param.
  bool check_param(Line& L) {
    L.setting = estimator::find_setting(L.name.c_str());
    estimator::SettingError why;
    if (L.setting == nullptr) {
      estimator::describe_unknown_setting(L.name.c_str(), &why);
      return fail(L.line, std::string("param: ") + why.text +
                              "; information that is not a setting goes in 'meta," + L.name +
                              ",VALUE'");
    }
    estimator::SettingValue v;
    if (estimator::parse_setting(*L.setting, L.value.c_str(), &v, &why) != estimator::Status::kOk)
      return fail(L.line, std::string("param: ") + why.text);
    const auto first = param_lines.find(L.name);
    if (first != param_lines.end())
      return fail(L.line, "param: " + L.name + " set twice (first at line " +
                              std::to_string(first->second) + ")");
    param_lines.emplace(L.name, L.line);
    return true;
  }

  bool start_scan(const Line& L) {
    if (last_scan != kNoTime && L.t_us <= last_scan)
      return fail(L.line,
                  "scan time does not increase (a second scan at the same t, or obs "
                  "lines of one scan separated by other records)");
    last_scan = L.t_us;
    group = Record{};
    group.type = RecordType::kScan;
    group.line = L.line;
    group.scan_t_s = L.t_s;
    group.scan.stamp_us = L.t_us;
    group.scan.count = 0;
    group_open = true;
    return L.is_obs ? add_obs(L) : true;
  }

  bool add_obs(const Line& L) {
    if (group.scan.count >= estimator::kMaxObservations) {
      if (options.overflow_is_error)
        return fail(L.line, "more than " + std::to_string(estimator::kMaxObservations) +
                                " observations in one scan");
      if (group.scan_dropped++ == 0) ++stats.overfull_scans;
      ++stats.dropped_observations;
      return true;
    }
    estimator::Observation& o = group.scan.obs[group.scan.count++];
    o.range_m = static_cast<float>(L.v[0]);
    o.bearing_rad = static_cast<float>(L.v[1]);
    o.known_id = L.id;
    ++stats.observations;
    return true;
  }

  bool emit_group(Record* out) {
    group_open = false;
    ++stats.scans;
    ++stats.records;
    *out = group;
    return true;
  }

  bool emit_single(const Line& L, Record* out) {
    Record r;
    r.type = L.type;
    r.line = L.line;
    switch (L.type) {
      case RecordType::kOdom:
      case RecordType::kTwist:
        if (last_motion != kNoTime && L.t_us <= last_motion)
          return fail(L.line, "motion record time does not increase");
        last_motion = L.t_us;
        if (L.type == RecordType::kOdom)
          r.odom = OdomRecord{L.t_s, L.v[0], L.v[1]};
        else
          r.twist = TwistRecord{L.t_s, L.v[0], L.v[1]};
        break;
      case RecordType::kGyro:
        if (last_gyro != kNoTime && L.t_us <= last_gyro)
          return fail(L.line, "gyro time does not increase");
        last_gyro = L.t_us;
        r.gyro = GyroRecord{L.t_s, L.v[0]};
        ++stats.gyros;
        break;
      case RecordType::kTruth:
        if (last_truth != kNoTime && L.t_us <= last_truth)
          return fail(L.line, "truth time does not increase");
        last_truth = L.t_us;
        r.truth = TruthRecord{L.t_s, L.v[0], L.v[1], L.v[2]};
        break;
      case RecordType::kLandmark:
        r.landmark = LandmarkRecord{L.id, L.v[0], L.v[1]};
        break;
      case RecordType::kParam:
        r.param = ParamRecord{L.name, L.value, L.setting};
        ++stats.params;
        break;
      case RecordType::kMeta:
        r.meta = MetaRecord{L.name, L.value};
        ++stats.metas;
        break;
      case RecordType::kScan:
        return fail(L.line, "internal: scan line routed as a single record");
    }
    ++stats.records;
    *out = r;
    return true;
  }

  ReadStatus next(Record* out, std::string* err) {
    auto error_out = [&]() {
      if (err) *err = error;
      return ReadStatus::kError;
    };
    if (failed) return error_out();
    if (in == nullptr) {
      failed = true;
      error = "log reader: no input opened";
      return error_out();
    }
    while (true) {
      Line L;
      if (have_held) {
        L = held;
        have_held = false;
      } else if (eof || !read_line(&L)) {
        if (failed) return error_out();
        if (group_open) {
          emit_group(out);
          return ReadStatus::kRecord;
        }
        return ReadStatus::kEnd;
      }
      if (L.type == RecordType::kScan) {
        if (group_open) {
          if (L.is_obs && L.t_us == group.scan.stamp_us) {
            if (!add_obs(L)) return error_out();
            continue;
          }
          held = L;
          have_held = true;
          emit_group(out);
          return ReadStatus::kRecord;
        }
        if (!start_scan(L)) return error_out();
        if (!L.is_obs) {  // empty-scan marker: complete at once
          emit_group(out);
          return ReadStatus::kRecord;
        }
        continue;
      }
      if (group_open) {
        held = L;
        have_held = true;
        emit_group(out);
        return ReadStatus::kRecord;
      }
      if (!emit_single(L, out)) return error_out();
      return ReadStatus::kRecord;
    }
  }
};

LogReader::LogReader() : impl_(std::make_unique<Impl>()) {}
LogReader::~LogReader() = default;

bool LogReader::open(const std::string& path, std::string* error, ReaderOptions options) {
  impl_ = std::make_unique<Impl>();
  impl_->name = path;
  impl_->options = options;
  impl_->file.open(path, std::ios::binary);
  if (!impl_->file) {
    impl_->failed = true;
    impl_->error = path + ": cannot open log file: " + std::strerror(errno);
    if (error) *error = impl_->error;
    return false;
  }
  impl_->in = &impl_->file;
  return true;
}

void LogReader::open_stream(std::istream* in, const std::string& name, ReaderOptions options) {
  impl_ = std::make_unique<Impl>();
  impl_->name = name;
  impl_->options = options;
  impl_->in = in;
}

ReadStatus LogReader::next(Record* out, std::string* error) {
  Record scratch;
  return impl_->next(out ? out : &scratch, error);
}

const ReaderStats& LogReader::stats() const {
  return impl_->stats;
}

// ---------------------------------------------------------------------------------------------

LogWriter::LogWriter(std::ostream* out) : out_(out) {}

namespace {
void put(std::ostream* out, const char* buf, int n) {
  if (out == nullptr || n <= 0) return;
  out->write(buf, n);
}
}  // namespace

void LogWriter::comment(const std::string& text) {
  std::string t = text;
  for (char& c : t)
    if (c == '\n' || c == '\r') c = ' ';
  *out_ << "# " << t << '\n';
}

namespace {
/// 'kind,key,value': commas and newlines in the key become '_', newlines in the value spaces.
void key_value(std::ostream* out, const char* kind, const std::string& key,
               const std::string& value) {
  std::string k = key, v = value;
  for (char& c : k)
    if (c == ',' || c == '\n' || c == '\r') c = '_';
  for (char& c : v)
    if (c == '\n' || c == '\r') c = ' ';
  *out << kind << ',' << k << ',' << v << '\n';
}
}  // namespace

void LogWriter::param(const std::string& name, const std::string& value) {
  key_value(out_, "param", name, value);
}

void LogWriter::meta(const std::string& key, const std::string& value) {
  key_value(out_, "meta", key, value);
}

void LogWriter::landmark(int32_t id, double x_m, double y_m) {
  char b[128];
  put(out_, b, std::snprintf(b, sizeof b, "landmark,%d,%.12g,%.12g\n", id, x_m, y_m));
}

void LogWriter::odom(double t_s, double l, double r) {
  char b[128];
  put(out_, b, std::snprintf(b, sizeof b, "odom,%.6f,%.12g,%.12g\n", t_s, l, r));
}

void LogWriter::twist(double t_s, double v, double w) {
  char b[128];
  put(out_, b, std::snprintf(b, sizeof b, "twist,%.6f,%.12g,%.12g\n", t_s, v, w));
}

void LogWriter::gyro(double t_s, double omega_radps) {
  char b[96];
  put(out_, b, std::snprintf(b, sizeof b, "gyro,%.6f,%.12g\n", t_s, omega_radps));
}

void LogWriter::truth(double t_s, double x, double y, double th) {
  char b[160];
  put(out_, b, std::snprintf(b, sizeof b, "truth,%.6f,%.12g,%.12g,%.12g\n", t_s, x, y, th));
}

void LogWriter::scan(double t_s, const estimator::Scan& s) {
  char b[160];
  if (s.count <= 0) {
    put(out_, b, std::snprintf(b, sizeof b, "scan,%.6f,0\n", t_s));
    return;
  }
  const int32_t n = s.count < estimator::kMaxObservations ? s.count : estimator::kMaxObservations;
  for (int32_t i = 0; i < n; ++i) {
    const estimator::Observation& o = s.obs[i];
    if (o.known_id >= 0)
      put(out_, b,
          std::snprintf(b, sizeof b, "obs,%.6f,%.9g,%.9g,%d\n", t_s, static_cast<double>(o.range_m),
                        static_cast<double>(o.bearing_rad), o.known_id));
    else
      put(out_, b,
          std::snprintf(b, sizeof b, "obs,%.6f,%.9g,%.9g\n", t_s, static_cast<double>(o.range_m),
                        static_cast<double>(o.bearing_rad)));
  }
}

void LogWriter::scan(const estimator::Scan& s) {
  scan(us_to_seconds(s.stamp_us), s);
}

bool LogWriter::ok() const {
  return out_ != nullptr && out_->good();
}

}  // namespace poleslam::logio
