// platform/runtime/runtime.hpp: the one estimation loop of every entry point (sim, replay,
// modbus-serve, the daemon): motion between scans, one filter step per scan, an odometry-only
// step when scans stop (the thesis's withoutMeasurements), and publishing.
//
// Inputs arrive as calls (the caller owns devices, logs or the simulator): wheel increments,
// twists, scans (extracted observations, or raw beams that go through reflector extraction here),
// and ticks of the caller's clock. Outputs go to a Sink after every scan step and every
// odometry-only step. Scoring, recording and simulation stay outside and plug in as sinks.
//
// Motion policy (RuntimeConfig::motion), to be chosen by measurement:
//   kPerScan  - wheel increments are summed and predicted once, right before the scan's update
//               (the thesis's iteration: odometry + scan; the historical behaviour);
//   kPerInput - every wheel increment is predicted when it arrives.
// A twist is held from its record to the next motion record or scan (it needs a dt), both ways.
// With the filter's `twist_delay_s` (a drive that lags its commands) a twist takes effect that long
// after its stamp: it waits in a fixed queue (kTwistQueue) and a scan at t integrates the twists
// commanded up to t - delay. 0 (the default): applied at the stamp, as before, bit for bit.
// With the filter's `gyro_turn` a yaw-rate sensor gives the heading: each gyro rate holds from its
// stamp to the next (as a twist does), and every motion interval's turn is the gyro's integral
// over it, the distance the odometry's. The filter gets that interval as a twist (v = distance /
// dt, omega = turn / dt), so both backends run it unchanged. An interval the gyro does not cover
// (before its first input, after a gap longer than gyro_timeout_s, or not yet resumed) keeps the
// odometry's own turn: counted (gyro_fallback_steps), never silent. An interval the odometry
// reports as standing still turns by 0, and its gyro reading is the bias (gyro_bias_standstill_s).
// Off: nothing changes.
//
// Memory: fixed after construction (no allocation in any call). Threading: one thread drives a
// Runtime; the filter is borrowed and must outlive it. Bad inputs are refused by the filter and
// counted here (RuntimeStats); nothing is dropped silently.
#pragma once

#include <cstdint>

#include "estimator/filter.hpp"
#include "estimator/reflector_extraction.hpp"
#include "estimator/track_monitor.hpp"
#include "hal/scan_frame.hpp"

namespace poleslam::runtime {

enum class MotionPolicy : uint8_t { kPerScan = 0, kPerInput = 1 };

/// "per_scan" / "per_input". @return false for anything else.
bool parse_motion_policy(const char* text, MotionPolicy* out);
const char* to_string(MotionPolicy p);

struct RuntimeConfig {
  MotionPolicy motion = MotionPolicy::kPerScan;
  /// No scan for this long while motion is pending: an odometry-only step publishes it (0: never;
  /// a log replay usually wants 0, a robot two or three scan periods).
  uint32_t odometry_only_after_us = 0;
  /// Raw scans (on_raw_scan) go through reflector extraction with this configuration.
  estimator::ReflectorConfig extraction;
};

/// Counters of one Runtime (all monotonic).
struct RuntimeStats {
  uint64_t wheel_inputs = 0;
  uint64_t twist_inputs = 0;
  /// Delayed twists applied early because the queue was full (twist_delay_s x input rate
  /// beyond Runtime::kTwistQueue); each one is applied at its own stamp instead.
  uint64_t twist_queue_overflows = 0;
  uint64_t gyro_inputs = 0;
  uint64_t rejected_gyro = 0;  ///< gyro inputs refused (not finite, |rate| > 100 rad/s, time back)
  /// gyro_turn on: motion steps whose turn came from the odometry because no live gyro covered
  /// the interval (none yet, or silent for longer than gyro_timeout_s).
  uint64_t gyro_fallback_steps = 0;
  uint64_t gyro_gaps = 0;  ///< the gyro resumed after being silent longer than gyro_timeout_s
  /// Standstills long enough (gyro_bias_standstill_s) to set the gyro's bias.
  uint64_t gyro_bias_estimates = 0;
  uint64_t motion_steps = 0;          ///< predict() calls the filter took
  uint64_t scans = 0;                 ///< scan steps (update() calls)
  uint64_t empty_scans = 0;           ///< scans that saw no pole
  uint64_t odometry_only_steps = 0;   ///< motion published without a scan
  uint64_t rejected_motion = 0;       ///< predict() refused (NaN, dt <= 0, ...)
  uint64_t rejected_scans = 0;        ///< update() refused
  uint64_t overfull_scans = 0;        ///< scans with more poles than kMaxObservations
  uint64_t dropped_observations = 0;  ///< the poles those scans lost
  uint64_t raw_scans = 0;             ///< raw scans extracted
  uint64_t rejected_raw_scans = 0;    ///< raw scans extraction refused (malformed beams)
  /// Reflector extraction's counters summed over the raw scans.
  uint64_t clusters = 0, extracted = 0, rejected_width = 0, rejected_narrow = 0, rejected_edge = 0,
           rejected_range = 0, rejected_flush = 0, invalid_beams = 0;
};

enum class StepKind : uint8_t { kScan = 0, kOdometryOnly = 1 };

/// What a sink receives after a step. `estimate` is the filter's (valid until the next call).
struct Published {
  StepKind kind = StepKind::kScan;
  uint64_t stamp_us = 0;  ///< the scan's stamp, or the motion's for an odometry-only step
  bool filter_ok = true;  ///< the step's filter call succeeded
  const estimator::Estimate* estimate = nullptr;
  /// The track monitor after this step (estimator/track_monitor.hpp): judged at scan steps only.
  const estimator::TrackQuality* track = nullptr;
};

class Sink {
 public:
  virtual ~Sink() = default;
  virtual void on_published(const Published& p) = 0;
};

class Runtime {
 public:
  /// Delayed twists held at most (0.17 s at 67 Hz needs 12; 1 s at 200 Hz needs 200).
  static constexpr int32_t kTwistQueue = 256;

  /// `filter` must be initialised. `sink` may be null (nothing published).
  Runtime(estimator::Filter* filter, const RuntimeConfig& config, Sink* sink = nullptr);

  void on_wheels(uint64_t stamp_us, double left_rad, double right_rad);
  void on_twist(uint64_t stamp_us, double v_mps, double omega_radps);
  /// A yaw-rate sensor's reading (rad/s, CCW positive), held until the next one. Used for the
  /// heading when the filter's gyro_turn is on; counted either way.
  void on_gyro(uint64_t stamp_us, double omega_radps);
  /// Pending motion, then the scan's update, then the sink. `dropped_observations`: poles the
  /// scan lost upstream for capacity (counted).
  void on_scan(const estimator::Scan& scan, int32_t dropped_observations = 0);
  /// Reflector extraction (the scanner frame is kept: the filter applies the mount), then on_scan.
  void on_raw_scan(const hal::ScanFrame& frame, uint64_t stamp_us);
  /// The caller's clock: an odometry-only step when scans stopped (odometry_only_after_us).
  void on_tick(uint64_t now_us);
  /// Applies motion still pending at the end of the input (no publication).
  void finish();

  const RuntimeStats& stats() const { return stats_; }
  /// The gyro bias learnt at standstill and subtracted (rad/s; 0 until a standstill was long
  /// enough).
  double gyro_bias_radps() const { return gyro_bias_; }
  /// Whether the estimate explains the scans (every successful scan step is judged).
  const estimator::TrackQuality& track() const { return monitor_.quality(); }
  const RuntimeConfig& config() const { return config_; }
  estimator::Filter& filter() { return *filter_; }
  void set_sink(Sink* sink) { sink_ = sink; }
  /// Drives another initialised filter from now on (the daemon's switch from SLAM to
  /// localisation). Call finish() first: motion pending for the old filter is not carried over.
  /// The track monitor starts afresh with the new filter's settings.
  void set_filter(estimator::Filter* filter) {
    filter_ = filter;
    monitor_.configure(filter->config());
    set_twist_delay(filter->config().geometry.twist_delay_s);
    set_gyro(filter->config().geometry);
  }
  /// RuntimeConfig::odometry_only_after_us, changed between calls (0: never).
  void set_odometry_only_after_us(uint32_t us) { config_.odometry_only_after_us = us; }

 private:
  void flush_motion(uint64_t until_us);
  void integrate_twist(uint64_t until_us);
  void apply_due_twists(uint64_t until_us);
  void set_twist_delay(float delay_s);
  void predict_wheels(uint64_t stamp_us, double left_rad, double right_rad);
  void set_gyro(const estimator::RobotGeometry& g);
  /// The gyro's turn from `from_us` to `until_us` (the end of the last interval consumed and
  /// this one's), less the learnt bias; 0 when the odometry says the robot stood `still` (whose
  /// gyro rate then feeds the bias). false when no live gyro covers the interval. Moves the
  /// consumption mark either way.
  bool take_gyro_turn(uint64_t from_us, uint64_t until_us, bool still, double* turn_rad);
  double gyro_angle_at(uint64_t t_us) const;
  void sync_gyro_mark(uint64_t t_us);
  /// One motion interval of `dt_s` as a twist to the filter: speed, and the turn over dt.
  void predict_as_twist(uint64_t stamp_us, double v_mps, double turn_rad, double dt_s);
  /// A predict() call's outcome into the counters (taken: a motion step; refused: counted).
  void count_prediction(estimator::Status s);
  void publish(StepKind kind, uint64_t stamp_us, bool ok);

  estimator::Filter* filter_;
  RuntimeConfig config_;
  Sink* sink_;
  RuntimeStats stats_;
  estimator::TrackMonitor monitor_;
  double pending_left_ = 0.0;
  double pending_right_ = 0.0;
  bool pending_odom_ = false;
  uint64_t pending_odom_stamp_ = 0;
  bool have_twist_ = false;
  uint64_t twist_stamp_ = 0;
  double twist_v_ = 0.0;
  double twist_w_ = 0.0;
  struct QueuedTwist {
    uint64_t effective_us;
    double v_mps;
    double omega_radps;
  };
  uint64_t twist_delay_us_ = 0;
  QueuedTwist twist_queue_[kTwistQueue] = {};
  int32_t queue_head_ = 0;  ///< oldest entry
  int32_t queue_count_ = 0;
  // gyro_turn: the gyro's integral (rad) up to gyro_stamp_, its current rate, the integral at the
  // end of the last motion interval consumed (mark), and the first stamp of its current run;
  // wheel_stamp_ ends the last wheel interval predicted.
  bool gyro_turn_ = false, have_gyro_ = false, have_wheel_stamp_ = false, have_mark_ = false;
  uint64_t gyro_timeout_us_ = 0, gyro_stamp_ = 0, gyro_run_start_ = 0, wheel_stamp_ = 0;
  uint64_t gyro_mark_us_ = 0;
  // The latest gyro readings with the integral at each: the integral at any recent time, exactly.
  struct GyroSample {
    uint64_t stamp_us;
    double angle_rad;
    double rate_radps;
  };
  static constexpr int32_t kGyroHistory = 64;
  GyroSample gyro_history_[kGyroHistory] = {};
  int32_t gyro_history_next_ = 0;
  int32_t gyro_history_count_ = 0;
  double gyro_rate_ = 0.0, gyro_angle_ = 0.0, gyro_mark_angle_ = 0.0;
  // The current standstill's raw gyro integral and duration, those of the standstills that set
  // the bias before it, the bias and the standstill it takes.
  double still_turn_ = 0.0, bias_turn_ = 0.0, gyro_bias_ = 0.0;
  uint64_t still_us_ = 0, bias_us_ = 0, bias_after_us_ = 0;
  bool motion_since_publish_ = false;  ///< predicted motion no sink has seen yet
  uint64_t last_motion_us_ = 0;
  uint64_t last_publish_us_ = 0;
  bool have_published_ = false;
  estimator::Scan scan_{};
  uint8_t reflective_[hal::ScanFrame::kMaxBeams] = {};
  uint8_t valid_[hal::ScanFrame::kMaxBeams] = {};
};

/// Borrowed RawScanView of a driver's or the simulator's ScanFrame. `reflective` and `valid`
/// are scratch arrays of ScanFrame::kMaxBeams owned by the caller.
estimator::RawScanView view_of(const hal::ScanFrame& frame, uint64_t stamp_us, uint8_t* reflective,
                               uint8_t* valid);

}  // namespace poleslam::runtime
