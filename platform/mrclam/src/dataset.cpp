// The MRCLAM adapter: three time-ordered files merged into one record stream (dataset.hpp).
#include "mrclam/dataset.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>

#include "estimator/capacity.hpp"
#include "mrclam/settings_embedded.hpp"
#include "row_file.hpp"
#include "units/angle.hpp"

namespace poleslam::mrclam {

bool parse_time_us(const char* text, uint64_t* out_us) {
  // Exact decimal parsing: the files' times are ~1.25e9 s with millisecond digits, where a
  // double would carry them only to ~0.2 us and re-basing would have to round twice.
  const char* p = text;
  uint64_t whole = 0;
  int whole_digits = 0;
  while (*p >= '0' && *p <= '9') {
    if (whole > (std::numeric_limits<uint64_t>::max() / 10 - 10) / 1000000) return false;
    whole = whole * 10 + static_cast<uint64_t>(*p - '0');
    ++whole_digits;
    ++p;
  }
  uint64_t frac = 0;
  int frac_digits = 0;
  bool round_up = false;
  if (*p == '.') {
    ++p;
    while (*p >= '0' && *p <= '9') {
      if (frac_digits < 6) {
        frac = frac * 10 + static_cast<uint64_t>(*p - '0');
      } else if (frac_digits == 6) {
        round_up = *p >= '5';
      }
      ++frac_digits;
      ++p;
    }
  }
  if (*p != '\0' || (whole_digits == 0 && frac_digits == 0)) return false;
  for (int k = frac_digits; k < 6; ++k) frac *= 10;
  *out_us = whole * 1000000 + frac + (round_up ? 1 : 0);
  return true;
}

bool parse_settings_yaml(const std::string& yaml_text, const std::string& name,
                         std::vector<logio::ParamRecord>* out, std::string* error) {
  out->clear();
  try {
    const YAML::Node root = YAML::Load(yaml_text);
    const YAML::Node filter = root["filter"];
    if (!filter || !filter.IsMap()) {
      *error = name + ": no 'filter:' mapping";
      return false;
    }
    for (const auto& kv : filter) {
      if (!kv.second.IsScalar()) {
        *error = name + ": filter." + kv.first.as<std::string>() + ": not a single value";
        return false;
      }
      out->push_back(logio::ParamRecord{kv.first.as<std::string>(), kv.second.as<std::string>()});
    }
  } catch (const YAML::Exception& e) {
    *error = name + ": " + e.what();
    return false;
  }
  return true;
}

bool dataset_settings(std::vector<logio::ParamRecord>* out, std::string* error) {
  return parse_settings_yaml(embedded::kDataset1SettingsYaml, "mrclam_dataset1.yaml", out, error);
}

namespace {

constexpr uint64_t kNoTime = std::numeric_limits<uint64_t>::max();

using units::kPi;


/// Commanded twist rows: duplicates superseded, pre-start rows folded into t = 0, gaps filled.
class OdometryStream {
 public:
  bool open(const std::string& path, std::string* error) {
    return file_.open(path, 2, error, true);
  }
  RowFile& file() { return file_; }

  /// Call once with the start instant before next().
  void start(uint64_t origin_us, uint64_t max_hold_us, uint64_t fill_us, uint64_t max_fill_us,
             DatasetStats* st) {
    origin_ = origin_us;
    max_hold_ = max_hold_us;
    fill_ = fill_us;
    max_fill_ = max_fill_us;
    st_ = st;
  }

  /// Time of the next record (kNoTime at the end). false on error.
  bool peek(uint64_t* t_us, std::string* error) {
    if (!fill_queue(error)) return false;
    *t_us = queue_pos_ < queue_.size() ? queue_[queue_pos_].t_us : kNoTime;
    return true;
  }
  void pop(logio::Record* out) {
    const Pending& p = queue_[queue_pos_++];
    out->type = logio::RecordType::kTwist;
    out->line = p.line;
    out->twist = logio::TwistRecord{logio::us_to_seconds(p.t_us - origin_), p.v, p.w};
    st_->twist_records++;
  }

 private:
  struct Pending {
    uint64_t t_us;
    double v, w;
    int64_t line;
  };

  /// Reads the next row into *row; false at the end or on error (then *error is set).
  bool read_row(Row* row, bool* end, std::string* error) {
    const int r = file_.read(row, error);
    st_->odometry_rows = file_.rows_read();
    st_->odometry_out_of_order = file_.rows_dropped();
    if (r < 0) return false;
    *end = r == 0;
    return true;
  }

  bool fill_queue(std::string* error) {
    if (queue_pos_ < queue_.size() || done_) return true;
    queue_.clear();
    queue_pos_ = 0;
    if (!have_cur_) {
      // First call: fold the rows before the start into the command in force at t = 0.
      Row held{};
      bool have_held = false;
      for (;;) {
        Row r{};
        bool end = false;
        if (!read_row(&r, &end, error)) return false;
        if (end) {
          if (have_held) {
            cur_ = held;
            cur_.t_us = origin_;
            have_cur_ = true;
          }
          break;
        }
        if (r.t_us < origin_) {
          if (have_held) st_->odometry_before_start++;
          held = r;
          have_held = true;
          continue;
        }
        if (have_held && r.t_us > origin_) {
          cur_ = held;
          cur_.t_us = origin_;
          nxt_ = r;
          have_nxt_ = true;
        } else {
          if (have_held) st_->odometry_before_start++;
          cur_ = r;
        }
        have_cur_ = true;
        break;
      }
      if (!have_cur_) {
        done_ = true;
        return true;
      }
    }
    // Find the row after cur_ (the file yields rows in time order; equal stamps supersede).
    for (;;) {
      if (!have_nxt_) {
        bool end = false;
        if (!read_row(&nxt_, &end, error)) return false;
        if (end) {
          queue_.push_back(Pending{cur_.t_us, cur_.v[0], cur_.v[1], cur_.line});
          done_ = true;
          return true;
        }
        have_nxt_ = true;
      }
      if (nxt_.t_us == cur_.t_us) {
        // Two commands logged in the same millisecond: the later one is what the robot ran.
        st_->odometry_duplicate_stamps++;
        cur_ = nxt_;
        have_nxt_ = false;
        continue;
      }
      break;
    }
    queue_.push_back(Pending{cur_.t_us, cur_.v[0], cur_.v[1], cur_.line});
    const uint64_t gap = nxt_.t_us - cur_.t_us;
    const double gap_s = static_cast<double>(gap) * 1e-6;
    if (gap_s > st_->odometry_longest_gap_s) st_->odometry_longest_gap_s = gap_s;
    if (gap > max_fill_) {
      // A logging outage, not a stall: the command is not assumed to hold through it.
      st_->odometry_long_gaps++;
    } else if (gap > max_hold_) {
      const uint64_t pieces = (gap + fill_ - 1) / fill_;
      st_->odometry_gaps_filled++;
      for (uint64_t j = 1; j < pieces; ++j) {
        queue_.push_back(Pending{cur_.t_us + gap * j / pieces, cur_.v[0], cur_.v[1], cur_.line});
        st_->odometry_fill_records++;
      }
    }
    cur_ = nxt_;
    have_nxt_ = false;
    return true;
  }

  RowFile file_;
  uint64_t origin_ = 0, max_hold_ = 0, fill_ = 1, max_fill_ = 0;
  DatasetStats* st_ = nullptr;
  Row cur_{}, nxt_{};
  bool have_cur_ = false, have_nxt_ = false, done_ = false;
  std::vector<Pending> queue_;
  size_t queue_pos_ = 0;
};

/// Camera frames: rows of one time grouped into one scan, barcodes mapped to subjects.
class MeasurementStream {
 public:
  bool open(const std::string& path, std::string* error) {
    return file_.open(path, 3, error, true);
  }

  void start(uint64_t origin_us, bool known_ids, const std::map<int32_t, int32_t>* subject_of,
             const std::map<int32_t, bool>* is_landmark, DatasetStats* st) {
    origin_ = origin_us;
    known_ids_ = known_ids;
    subject_of_ = subject_of;
    is_landmark_ = is_landmark;
    st_ = st;
    last_scan_t_ = origin_us;
  }

  bool peek(uint64_t* t_us, std::string* error) {
    if (!have_frame_ && !done_ && !read_frame(error)) return false;
    *t_us = have_frame_ ? frame_t_ : kNoTime;
    return true;
  }
  void pop(logio::Record* out) {
    out->type = logio::RecordType::kScan;
    out->line = frame_line_;
    out->scan_t_s = logio::us_to_seconds(frame_t_ - origin_);
    out->scan = scan_;
    out->scan.stamp_us = frame_t_ - origin_;
    out->scan_dropped = frame_dropped_;
    const double gap_s = static_cast<double>(frame_t_ - last_scan_t_) * 1e-6;
    if (gap_s > st_->longest_scan_gap_s) st_->longest_scan_gap_s = gap_s;
    last_scan_t_ = frame_t_;
    st_->scans++;
    st_->observations += scan_.count;
    if (scan_.count > st_->largest_scan) st_->largest_scan = scan_.count;
    have_frame_ = false;
  }

 private:
  bool read_row(std::string* error) {
    const int r = file_.read(&row_, error);
    st_->measurement_rows = file_.rows_read();
    st_->measurements_out_of_order = file_.rows_dropped();
    if (r < 0) return false;
    have_row_ = r > 0;
    return true;
  }

  /// Adds one row of the open frame to the scan (or counts why it is dropped).
  bool take(const Row& r, std::string* error) {
    const double barcode_d = r.v[0];
    if (barcode_d != std::floor(barcode_d) || barcode_d < 0.0 || barcode_d > 1e6) {
      *error = file_.where(r.line) + "barcode '" + std::to_string(barcode_d) +
               "' is not a non-negative integer";
      return false;
    }
    const int32_t barcode = static_cast<int32_t>(barcode_d);
    const double range = r.v[1];
    const double bearing = r.v[2];
    if (!(range > 0.0) || !(std::fabs(bearing) <= kPi)) {
      st_->measurements_invalid++;
      return true;
    }
    int32_t id = -1;
    const auto s = subject_of_->find(barcode);
    if (s == subject_of_->end()) {
      st_->clutter_detections++;
      st_->clutter_by_barcode[barcode]++;
    } else if (is_landmark_->count(s->second) == 0) {
      st_->robot_detections_dropped++;
      st_->robot_dropped_by_subject[s->second]++;
      return true;
    } else {
      st_->landmark_detections++;
      if (known_ids_) id = s->second;
    }
    if (scan_.count >= static_cast<int32_t>(estimator::kMaxObservations)) {
      st_->scan_overflow_dropped++;
      frame_dropped_++;
      return true;
    }
    estimator::Observation& o = scan_.obs[scan_.count++];
    o.range_m = static_cast<float>(range);
    o.bearing_rad = static_cast<float>(bearing);
    o.known_id = id;
    return true;
  }

  /// Reads rows until one frame with at least one observation is complete (or the end).
  bool read_frame(std::string* error) {
    for (;;) {
      if (!have_row_ && !read_row(error)) return false;
      if (!have_row_) {
        done_ = true;
        return true;
      }
      const uint64_t t = row_.t_us;
      if (t < origin_) {
        // The whole frame of this time is dropped, row by row.
        while (have_row_ && row_.t_us == t) {
          st_->measurements_before_start++;
          if (!read_row(error)) return false;
        }
        continue;
      }
      scan_ = estimator::Scan{};
      frame_dropped_ = 0;
      frame_t_ = t;
      frame_line_ = row_.line;
      while (have_row_ && row_.t_us == t) {
        if (!take(row_, error)) return false;
        if (!read_row(error)) return false;
      }
      if (scan_.count == 0) {
        st_->frames_without_landmarks++;
        continue;
      }
      have_frame_ = true;
      return true;
    }
  }

  RowFile file_;
  uint64_t origin_ = 0;
  bool known_ids_ = false;
  const std::map<int32_t, int32_t>* subject_of_ = nullptr;
  const std::map<int32_t, bool>* is_landmark_ = nullptr;
  DatasetStats* st_ = nullptr;
  Row row_{};
  bool have_row_ = false, have_frame_ = false, done_ = false;
  uint64_t frame_t_ = 0, last_scan_t_ = 0;
  int64_t frame_line_ = 0;
  int32_t frame_dropped_ = 0;
  estimator::Scan scan_{};
};

/// Ground truth rows; the pose at the start instant is interpolated from the rows around it.
class TruthStream {
 public:
  bool open(const std::string& path, std::string* error) {
    return file_.open(path, 3, error, true);
  }
  RowFile& file() { return file_; }
  void start(uint64_t origin_us, DatasetStats* st) {
    origin_ = origin_us;
    st_ = st;
  }

  bool peek(uint64_t* t_us, std::string* error) {
    if (!have_out_ && !done_ && !advance(error)) return false;
    *t_us = have_out_ ? out_.t_us : kNoTime;
    return true;
  }
  void pop(logio::Record* out) {
    out->type = logio::RecordType::kTruth;
    out->line = out_.line;
    out->truth = logio::TruthRecord{logio::us_to_seconds(out_.t_us - origin_), out_.v[0], out_.v[1],
                                    units::wrap_angle(out_.v[2])};
    st_->truth_records++;
    last_t_ = out_.t_us;
    have_out_ = false;
  }

 private:
  bool check_finite(const Row& r, std::string* error) {
    if (std::isfinite(r.v[0]) && std::isfinite(r.v[1]) && std::isfinite(r.v[2])) return true;
    *error = file_.where(r.line) + "pose is not finite";
    return false;
  }

  bool advance(std::string* error) {
    for (;;) {
      if (have_pending_) {
        out_ = pending_;
        have_pending_ = false;
        have_out_ = true;
        return true;
      }
      Row r{};
      const int got = file_.read(&r, error);
      st_->truth_rows = file_.rows_read();
      st_->truth_out_of_order = file_.rows_dropped() + repeated_;
      if (got < 0) return false;
      if (got == 0) {
        done_ = true;
        return true;
      }
      if (!check_finite(r, error)) return false;
      if ((last_t_ != kNoTime && r.t_us <= last_t_) || (have_before_ && r.t_us <= before_.t_us)) {
        ++repeated_;  // a second pose at the same instant
        st_->truth_out_of_order = file_.rows_dropped() + repeated_;
        continue;
      }
      if (r.t_us < origin_) {
        st_->truth_before_start++;
        before_ = r;
        have_before_ = true;
        continue;
      }
      if (have_before_ && r.t_us > origin_) {
        // The pose at t = 0, between the last row before the start and this one.
        const double f = static_cast<double>(origin_ - before_.t_us) /
                         static_cast<double>(r.t_us - before_.t_us);
        Row at = before_;
        at.t_us = origin_;
        at.v[0] = before_.v[0] + f * (r.v[0] - before_.v[0]);
        at.v[1] = before_.v[1] + f * (r.v[1] - before_.v[1]);
        at.v[2] = before_.v[2] + f * units::wrap_angle(r.v[2] - before_.v[2]);
        out_ = at;
        pending_ = r;
        have_pending_ = true;
      } else {
        out_ = r;
      }
      have_before_ = false;
      have_out_ = true;
      return true;
    }
  }

  RowFile file_;
  uint64_t origin_ = 0, last_t_ = kNoTime;
  int64_t repeated_ = 0;
  DatasetStats* st_ = nullptr;
  Row before_{}, pending_{}, out_{};
  bool have_before_ = false, have_pending_ = false, have_out_ = false, done_ = false;
};

bool file_exists(const std::string& path) {
  std::ifstream f(path);
  return static_cast<bool>(f);
}

}  // namespace

struct DatasetReader::Impl {
  DatasetOptions options;
  DatasetStats stats;
  std::map<int32_t, int32_t> subject_of;
  std::map<int32_t, bool> is_landmark;
  std::vector<LandmarkTruth> landmarks;
  std::vector<logio::ParamRecord> settings;
  std::string truth_path;
  OdometryStream odom;
  MeasurementStream meas;
  TruthStream truth;
  bool have_truth = false;
  uint64_t origin_us = 0;
  size_t settings_pos = 0, landmark_pos = 0;
  bool failed = false;
  std::string error;

  bool fail(const std::string& e) {
    failed = true;
    error = e;
    return false;
  }

  bool read_tables() {
    const std::string barcodes = options.dir + "/Barcodes.dat";
    RowFile bf;
    if (!bf.open(barcodes, 1, &error)) return fail(error);
    // Barcodes.dat has no time column: both columns are integers, read through the row parser
    // (the first column as a "time" in whole units).
    Row r{};
    int got;
    while ((got = bf.read(&r, &error)) > 0) {
      const int64_t subject = static_cast<int64_t>(r.t_us / 1000000);
      if (r.t_us % 1000000 != 0 || r.v[0] != std::floor(r.v[0]) || r.v[0] < 0)
        return fail(bf.where(r.line) + "expected two integers (subject barcode)");
      subject_of[static_cast<int32_t>(r.v[0])] = static_cast<int32_t>(subject);
    }
    if (got < 0) return fail(error);
    const std::string lm = options.dir + "/Landmark_Groundtruth.dat";
    RowFile lf;
    if (!lf.open(lm, 4, &error)) return fail(error);
    while ((got = lf.read(&r, &error)) > 0) {
      if (r.t_us % 1000000 != 0) return fail(lf.where(r.line) + "subject is not an integer");
      for (int k = 0; k < 4; ++k) {
        if (!std::isfinite(r.v[k])) return fail(lf.where(r.line) + "not finite");
      }
      const int32_t subject = static_cast<int32_t>(r.t_us / 1000000);
      landmarks.push_back(LandmarkTruth{subject, r.v[0], r.v[1], r.v[2], r.v[3]});
      is_landmark[subject] = true;
    }
    if (got < 0) return fail(error);
    if (landmarks.empty()) return fail(lm + ": no landmarks");
    return true;
  }

  std::string find_truth() const {
    const std::string& g = options.groundtruth_file;
    if (g == "none") return "";
    if (!g.empty()) return g;
    const std::string own =
        options.dir + "/Robot" + std::to_string(options.robot) + "_Groundtruth.dat";
    if (file_exists(own)) return own;
    const std::string derived =
        options.dir + "/derived_echen4628_fastslam1/Robot1_Groundtruth_reconstructed.dat";
    if (options.robot == 1 && file_exists(derived)) return derived;
    return "";
  }
};

DatasetReader::DatasetReader() : impl_(std::make_unique<Impl>()) {}
DatasetReader::~DatasetReader() = default;

bool DatasetReader::open(const DatasetOptions& options, std::string* error) {
  impl_ = std::make_unique<Impl>();
  Impl& m = *impl_;
  m.options = options;
  auto bad = [&](const std::string& e) {
    m.fail(e);
    *error = e;
    return false;
  };
  if (options.robot < 1 || options.robot > 99) return bad("mrclam: robot must be 1..99");
  if (!(options.max_hold_s > 0.0) || !(options.fill_period_s > 0.0) ||
      options.fill_period_s > options.max_hold_s ||
      !(options.max_fill_gap_s >= options.max_hold_s) || options.max_fill_gap_s > 60.0) {
    return bad("mrclam: need 0 < fill_period_s <= max_hold_s <= max_fill_gap_s <= 60 s");
  }
  if (!m.read_tables()) return bad(m.error);
  if (options.emit_settings && !dataset_settings(&m.settings, &m.error)) return bad(m.error);
  const std::string base = options.dir + "/Robot" + std::to_string(options.robot);
  if (!m.odom.open(base + "_Odometry.dat", &m.error)) return bad(m.error);
  if (!m.meas.open(base + "_Measurement.dat", &m.error)) return bad(m.error);
  m.truth_path = m.find_truth();
  m.have_truth = !m.truth_path.empty();
  if (m.have_truth && !m.truth.open(m.truth_path, &m.error)) return bad(m.error);

  // The start instant: the first odometry row, or the first truth row when later.
  uint64_t first_odom = 0, first_truth = 0;
  if (!m.odom.file().first_time(&first_odom, &m.error)) return bad(m.error);
  if (first_odom == kNoTime) return bad(base + "_Odometry.dat: no data rows");
  m.origin_us = first_odom;
  if (m.have_truth) {
    if (!m.truth.file().first_time(&first_truth, &m.error)) return bad(m.error);
    if (first_truth == kNoTime) return bad(m.truth_path + ": no data rows");
    if (first_truth > m.origin_us) m.origin_us = first_truth;
  }
  m.odom.start(m.origin_us, static_cast<uint64_t>(std::llround(options.max_hold_s * 1e6)),
               static_cast<uint64_t>(std::llround(options.fill_period_s * 1e6)),
               static_cast<uint64_t>(std::llround(options.max_fill_gap_s * 1e6)), &m.stats);
  m.meas.start(m.origin_us, options.known_ids, &m.subject_of, &m.is_landmark, &m.stats);
  m.truth.start(m.origin_us, &m.stats);
  return true;
}

logio::ReadStatus DatasetReader::next(logio::Record* out, std::string* error) {
  Impl& m = *impl_;
  if (m.failed) {
    *error = m.error;
    return logio::ReadStatus::kError;
  }
  if (m.settings_pos < m.settings.size()) {
    out->type = logio::RecordType::kParam;
    out->line = 0;
    out->param = m.settings[m.settings_pos++];
    return logio::ReadStatus::kRecord;
  }
  if (m.landmark_pos < m.landmarks.size()) {
    const LandmarkTruth& l = m.landmarks[m.landmark_pos++];
    out->type = logio::RecordType::kLandmark;
    out->line = 0;
    out->landmark = logio::LandmarkRecord{l.subject, l.x_m, l.y_m};
    return logio::ReadStatus::kRecord;
  }
  uint64_t t_odom = kNoTime, t_meas = kNoTime, t_truth = kNoTime;
  if (!m.odom.peek(&t_odom, &m.error) || !m.meas.peek(&t_meas, &m.error) ||
      (m.have_truth && !m.truth.peek(&t_truth, &m.error))) {
    m.failed = true;
    *error = m.error;
    return logio::ReadStatus::kError;
  }
  // Equal times: motion first, then the scan, then truth (the log format's convention).
  if (t_odom != kNoTime && t_odom <= t_meas && t_odom <= t_truth) {
    m.odom.pop(out);
  } else if (t_meas != kNoTime && t_meas <= t_truth) {
    m.meas.pop(out);
  } else if (t_truth != kNoTime) {
    m.truth.pop(out);
  } else {
    return logio::ReadStatus::kEnd;
  }
  return logio::ReadStatus::kRecord;
}

uint64_t DatasetReader::time_origin_us() const {
  return impl_->origin_us;
}
const std::string& DatasetReader::groundtruth_path() const {
  return impl_->truth_path;
}
const std::vector<LandmarkTruth>& DatasetReader::landmarks() const {
  return impl_->landmarks;
}
const std::map<int32_t, int32_t>& DatasetReader::subject_of_barcode() const {
  return impl_->subject_of;
}
const DatasetStats& DatasetReader::stats() const {
  return impl_->stats;
}

}  // namespace poleslam::mrclam
