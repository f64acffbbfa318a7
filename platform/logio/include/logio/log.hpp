// platform/logio/log.hpp: the PoleSLAM text log (docs/log_format.md), writer and streaming reader.
//
// One record per line, comma separated, '#' starts a comment line:
//   odom,t,left_rad,right_rad          wheel rotation increments since the previous odom
//   twist,t,v_mps,omega_radps          body twist, held until the next motion record
//   gyro,t,omega_radps                 a yaw-rate sensor's reading, held until the next gyro line
//   obs,t,range_m,bearing_rad[,id]     one pole; consecutive obs lines with the same t = one scan
//   scan,t,0                           a scan with no poles (the empty-scan marker)
//   truth,t,x_m,y_m,theta_rad          ground-truth pose
//   landmark,id,x_m,y_m                ground-truth pole position
//   param,name,value                   a filter setting (docs/config.md); unknown names are errors
//   meta,key,value                     information about the run (world name, seed, ...)
// t is in seconds (>= 0) of one monotonic clock; the writer prints microseconds (6 decimals).
//
// Host tooling: allocation is fine here. Threading: one reader/writer per thread.
#pragma once

#include <cstdint>
#include <cstdio>
#include <fstream>
#include <istream>
#include <memory>
#include <string>

#include "estimator/config_table.hpp"
#include "estimator/types.hpp"

namespace poleslam::logio {

/// Seconds (as logged) -> microseconds, rounded to the nearest microsecond.
uint64_t seconds_to_us(double t_s);
double us_to_seconds(uint64_t t_us);

enum class RecordType : uint8_t { kOdom, kTwist, kScan, kTruth, kLandmark, kParam, kMeta, kGyro };

struct OdomRecord {
  double t_s = 0.0;
  double left_rad = 0.0;
  double right_rad = 0.0;
};

/// dt is NOT in the line: it is the time from this record to the next motion record (odom or
/// twist). The reader does not look ahead; consumers hold the twist until the next motion record.
struct TwistRecord {
  double t_s = 0.0;
  double v_mps = 0.0;
  double omega_radps = 0.0;
};

/// A yaw-rate sensor (gyro) reading, CCW positive, held until the next gyro record. The filter
/// takes the heading from these when its setting gyro_turn is on (platform/runtime).
struct GyroRecord {
  double t_s = 0.0;
  double omega_radps = 0.0;
};

struct TruthRecord {
  double t_s = 0.0;
  double x_m = 0.0;
  double y_m = 0.0;
  double theta_rad = 0.0;
};

struct LandmarkRecord {
  int32_t id = 0;
  double x_m = 0.0;
  double y_m = 0.0;
};

/// A filter setting. The reader has checked the name against the settings table and the value
/// against the setting's type and range: applying it cannot fail.
struct ParamRecord {
  std::string name;
  std::string value;  ///< everything after the second comma, blanks trimmed
  const estimator::Setting* setting = nullptr;  ///< the table's row (static storage)
};

/// Information about the run that is not a setting (world, simulator seed, source, ...).
struct MetaRecord {
  std::string key;
  std::string value;  ///< everything after the second comma, blanks trimmed
};

/// One typed record. Only the member named by `type` is meaningful.
struct Record {
  RecordType type = RecordType::kOdom;
  int64_t line = 0;  ///< line number of the record's (first) line, 1-based
  OdomRecord odom;
  TwistRecord twist;
  GyroRecord gyro;
  TruthRecord truth;
  LandmarkRecord landmark;
  ParamRecord param;
  MetaRecord meta;
  double scan_t_s = 0.0;     ///< kScan: the scan's time
  estimator::Scan scan;      ///< kScan: stamp_us = seconds_to_us(scan_t_s)
  int32_t scan_dropped = 0;  ///< kScan: obs lines beyond kMaxObservations (dropped)
};

struct ReaderOptions {
  /// More than kMaxObservations obs lines in one scan: false (default) keeps the first
  /// kMaxObservations, drops the rest and counts them (Record::scan_dropped and
  /// ReaderStats::dropped_observations); true makes it an error.
  bool overflow_is_error = false;
};

struct ReaderStats {
  int64_t lines = 0;
  int64_t records = 0;
  int64_t scans = 0;
  int64_t observations = 0;
  int64_t dropped_observations = 0;  ///< obs lines beyond kMaxObservations in a scan
  int64_t overfull_scans = 0;        ///< scans that had such lines
  int64_t gyros = 0;                 ///< gyro records
  int64_t params = 0;
  int64_t metas = 0;
  int64_t comments = 0;
};

enum class ReadStatus : uint8_t { kRecord, kEnd, kError };

/// Streaming reader. Lines are read one at a time; obs lines are grouped into scans (one line
/// of look-ahead). After kError the reader stays in error; *error reads "FILE:LINE: message".
class LogReader {
 public:
  LogReader();
  ~LogReader();
  LogReader(const LogReader&) = delete;
  LogReader& operator=(const LogReader&) = delete;

  /// Opens a file. @return false with *error naming the file.
  bool open(const std::string& path, std::string* error, ReaderOptions options = {});
  /// Reads from a caller-owned stream (kept alive by the caller); `name` is used in errors.
  void open_stream(std::istream* in, const std::string& name, ReaderOptions options = {});

  /// Next record. kError: *error is set ("FILE:LINE: message").
  ReadStatus next(Record* out, std::string* error);

  const ReaderStats& stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Writer. Numbers are printed so that floats read back bit-exact (9 significant digits) and
/// doubles to 12 significant digits; times with 6 decimals (microseconds).
class LogWriter {
 public:
  /// Writes to a caller-owned stream.
  explicit LogWriter(std::ostream* out);

  void comment(const std::string& text);  ///< '# text' (newlines in text become spaces)
  /// 'param,name,value': name must be a setting (docs/config.md) or readers refuse the log.
  void param(const std::string& name, const std::string& value);
  /// 'meta,key,value' (commas in key become '_', newlines in value spaces).
  void meta(const std::string& key, const std::string& value);
  void landmark(int32_t id, double x_m, double y_m);
  void odom(double t_s, double left_rad, double right_rad);
  void twist(double t_s, double v_mps, double omega_radps);
  void gyro(double t_s, double omega_radps);
  void truth(double t_s, double x_m, double y_m, double theta_rad);
  /// One scan at t_s: one obs line per observation (with ",id" when known_id >= 0), or the
  /// empty-scan marker 'scan,t,0' when scan.count == 0. scan.stamp_us is not used.
  void scan(double t_s, const estimator::Scan& scan);
  /// Same, stamped with scan.stamp_us.
  void scan(const estimator::Scan& scan);

  /// false once any write failed.
  bool ok() const;

 private:
  std::ostream* out_;
};

}  // namespace poleslam::logio
