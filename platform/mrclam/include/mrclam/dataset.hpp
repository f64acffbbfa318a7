// platform/mrclam/dataset.hpp: the UTIAS MRCLAM data set (Leung et al., IJRR 2011) as a stream of
// PoleSLAM log records (logio::Record), so `poleslam replay --format mrclam` runs it through the
// same loop as a text log. docs/mrclam.md describes the files, the choices and the noise models.
//
// What one robot's files become (times re-based: t = 0 at the start instant, see below):
//   param     the adapter's filter settings (mrclam_dataset1.yaml, embedded at build time),
//   landmark  Landmark_Groundtruth.dat (subject number = landmark id),
//   twist     RobotN_Odometry.dat: commanded (v, omega), each row held until the next,
//   scan      RobotN_Measurement.dat: the rows of one camera frame (same time) as one scan,
//   truth     the robot's ground truth, when there is one.
// Measurement rows carry a barcode: mapped through Barcodes.dat to a subject. Subjects with a
// landmark truth are landmarks (kept; their subject number is Observation::known_id only with
// known_ids); the other subjects are robots (dropped, counted); barcodes in no table are
// spurious detections (kept as clutter with known_id -1, counted). Every row that does not reach
// the filter unchanged is counted in DatasetStats.
//
// Start instant: the first odometry row, or the first truth row when the truth starts later
// (the filter needs both the motion and, where it exists, the pose at its start). Rows before
// it: odometry dropped except the command in force, which is re-issued at t = 0; measurements
// dropped; truth dropped after interpolating the pose at t = 0 (emitted as the first truth).
//
// Odometry gaps (the logger stalls for up to 1.3 s while the robot keeps executing its last
// command; docs/mrclam.md): a gap longer than max_hold_s is split into even pieces of at most
// fill_period_s by re-issuing the held command, so the motion model, which draws its noise once
// per input and holds it over the input's dt, spreads the particles in a gap as it does
// elsewhere in the data instead of by one long, large draw; each re-issued record is counted.
//
// Host tooling (allocates; streams the three large files with two rows of look-ahead each).
// Errors: malformed rows, missing files and non-finite numbers stop the reader with a message
// "FILE:LINE: what"; rows out of time order are dropped and counted (a real log can hiccup),
// including an isolated corrupt stamp far ahead, which would otherwise open a huge gap and make
// every later row "out of order".
// Threading: one reader per thread.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "estimator/types.hpp"
#include "logio/log.hpp"

namespace poleslam::mrclam {

struct DatasetOptions {
  std::string dir;         ///< the MRCLAM_DatasetN folder
  int32_t robot = 1;       ///< 1..99: reads RobotN_Odometry.dat and RobotN_Measurement.dat
  bool known_ids = false;  ///< landmarks' subject numbers as Observation::known_id
  /// Ground truth in the MRCLAM format (t x y theta). Empty: DIR/RobotN_Groundtruth.dat if it
  /// exists, else for robot 1 DIR/derived_echen4628_fastslam1/Robot1_Groundtruth_reconstructed.dat
  /// if it exists, else none. "none": do not read any truth.
  std::string groundtruth_file;
  /// Emit the adapter's filter settings as param records (first in the stream).
  bool emit_settings = true;
  double max_hold_s = 0.1;      ///< odometry gaps longer than this are filled ...
  double fill_period_s = 0.02;  ///< ... with the held command at most this far apart ...
  /// ... up to this long: a longer gap is a logging outage, not a stall; it is not filled (the
  /// filter refuses a twist held longer than 10 s, and counts it).
  double max_fill_gap_s = 10.0;
};

struct DatasetStats {
  int64_t odometry_rows = 0;              ///< data rows in RobotN_Odometry.dat
  int64_t odometry_duplicate_stamps = 0;  ///< rows at the time of the next row: superseded by it
  /// Rows dropped to keep time in order: older than the last row passed on, or a spike (later
  /// than the next row while that one follows on in order). Likewise for the other files.
  int64_t odometry_out_of_order = 0;
  int64_t odometry_before_start = 0;  ///< rows before the start instant: dropped
  int64_t odometry_gaps_filled = 0;   ///< gaps longer than max_hold_s
  int64_t odometry_fill_records = 0;  ///< twist records re-issued inside those gaps
  int64_t odometry_long_gaps = 0;     ///< gaps longer than max_fill_gap_s (not filled)
  double odometry_longest_gap_s = 0.0;
  int64_t twist_records = 0;  ///< twist records emitted (rows kept + re-issued)

  int64_t measurement_rows = 0;           ///< data rows in RobotN_Measurement.dat
  int64_t landmark_detections = 0;        ///< rows of landmark barcodes (kept)
  int64_t clutter_detections = 0;         ///< rows of barcodes in no table (kept, id -1)
  int64_t robot_detections_dropped = 0;   ///< rows of robots' barcodes (dropped)
  int64_t measurements_before_start = 0;  ///< rows before the start instant: dropped
  int64_t measurements_out_of_order = 0;  ///< rows dropped to keep time in order
  int64_t measurements_invalid = 0;       ///< range <= 0 or |bearing| > pi: dropped
  int64_t scan_overflow_dropped = 0;      ///< rows beyond kMaxObservations in one frame: dropped
  int64_t frames_without_landmarks = 0;   ///< frames whose every row was dropped: no scan
  int64_t scans = 0;                      ///< scans emitted (camera frames)
  int64_t observations = 0;               ///< observations in those scans
  int32_t largest_scan = 0;
  double longest_scan_gap_s = 0.0;  ///< longest time between two scans
  /// Row counts per barcode that is in no table, and per robot subject dropped.
  std::map<int32_t, int64_t> clutter_by_barcode;
  std::map<int32_t, int64_t> robot_dropped_by_subject;

  int64_t truth_rows = 0;          ///< data rows in the ground-truth file
  int64_t truth_before_start = 0;  ///< rows before the start instant (used for t = 0 only)
  int64_t truth_out_of_order = 0;  ///< rows dropped to keep time in order, or repeated stamps
  int64_t truth_records = 0;       ///< truth records emitted
};

/// One landmark of Landmark_Groundtruth.dat.
struct LandmarkTruth {
  int32_t subject = 0;
  double x_m = 0.0;
  double y_m = 0.0;
  double x_sd_m = 0.0;
  double y_sd_m = 0.0;
};

/// The adapter's filter settings (platform/mrclam/mrclam_dataset1.yaml, `filter:` mapping of
/// configuration names to values), in file order. @return false with *error if the embedded
/// file does not parse (a build defect).
bool dataset_settings(std::vector<logio::ParamRecord>* out, std::string* error);

/// Parses a `filter:` mapping of a settings YAML text (name: value pairs, in order).
bool parse_settings_yaml(const std::string& yaml_text, const std::string& name,
                         std::vector<logio::ParamRecord>* out, std::string* error);

class DatasetReader {
 public:
  DatasetReader();
  ~DatasetReader();
  DatasetReader(const DatasetReader&) = delete;
  DatasetReader& operator=(const DatasetReader&) = delete;

  /// Reads the small tables, opens the robot's files and finds the start instant.
  /// @return false with *error naming the file (and line) that failed.
  bool open(const DatasetOptions& options, std::string* error);

  /// Next record in time order (param and landmark records first). kError: *error is
  /// "FILE:LINE: message" and the reader stays in error.
  logio::ReadStatus next(logio::Record* out, std::string* error);

  /// Dataset clock (microseconds since the Unix epoch, as in the files) of t = 0.
  uint64_t time_origin_us() const;
  /// The ground-truth file read ("" when none).
  const std::string& groundtruth_path() const;
  const std::vector<LandmarkTruth>& landmarks() const;
  /// Subject number of each barcode (Barcodes.dat).
  const std::map<int32_t, int32_t>& subject_of_barcode() const;
  const DatasetStats& stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Parses a decimal time in seconds ("1248272272.841") exactly into microseconds (more than six
/// decimals are rounded half up). @return false for anything but digits with one optional '.'.
bool parse_time_us(const char* text, uint64_t* out_us);

}  // namespace poleslam::mrclam
