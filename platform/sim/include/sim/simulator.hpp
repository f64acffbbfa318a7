// platform/sim/simulator.hpp: the 2D world simulator (a differential-drive robot among walls,
// reflective poles and walking people) that knows ground truth.
//
// Host tooling: used by `poleslam sim`, the device emulators (SICK, CAN) and modbus-serve.
// Deterministic: the same WorldConfig and seed give the same ticks, bit for bit, on any compiler
// and standard library (own Philox-based draws, no std:: distributions; docs/simulator.md).
//
// Frames: world W (metres, x right, y up); robot R (x forward, y left, origin at the drive axle
// centre); scanner S (mounted at LidarConfig::mount_* in R). Angles CCW positive.
// Threading: a Simulator is a plain value-owning object; use one per thread.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "hal/scan_frame.hpp"
#include "units/angle.hpp"

namespace poleslam::sim {

struct Vec2 {
  double x_m = 0.0;
  double y_m = 0.0;
};

struct Wall {
  Vec2 a, b;
  bool reflective = false;  ///< a reflective strip: every beam hitting it is flagged reflective
};

struct Pole {
  int32_t id = 0;
  Vec2 centre;
  double radius_m = 0.025;
};

/// A person walking back and forth between two points (occludes poles and walls).
struct Walker {
  Vec2 a, b;
  double speed_mps = 1.0;
  double radius_m = 0.25;
  double phase_s = 0.0;  ///< time offset along the a->b->a cycle at t = 0
};

struct RobotConfig {
  double wheel_radius_m = 0.10;
  double track_width_m = 0.53;
  double max_speed_mps = 0.5;
  double max_yaw_rate_radps = 0.8;
  double max_accel_mps2 = 0.5;           ///< |dv/dt| limit of the controller
  double max_yaw_accel_radps2 = 2.0;     ///< |d omega/dt| limit (smooth turns)
  double lookahead_m = 0.8;              ///< pure-pursuit lookahead distance along the path
  double control_period_s = 0.02;        ///< simulation / encoder tick (50 Hz)
  double encoder_counts_per_rev = 4096;  ///< quantisation of the wheel angle
  double slip_sigma_rel = 0.01;          ///< per-tick wheel slip noise, relative to rotation
  /// Systematic radius error (calibration mismatch): both true radii = nominal * (1 + this).
  double wheel_radius_error_rel = 0.0;
  /// Left/right radius mismatch: left = nominal*(1+e+d/2), right = nominal*(1+e-d/2).
  double wheel_radius_diff_rel = 0.0;
};

struct LidarConfig {
  double mount_x_m = 0.20;  ///< scanner origin in the robot frame
  double mount_y_m = 0.0;
  double mount_yaw_rad = 0.0;
  double fov_rad = units::kPi;               ///< 180 deg, centred on the scanner's x axis
  double step_rad = 0.5 * units::kDegToRad;  ///< 0.5 deg -> 361 beams
  double max_range_m = 8.0;
  double resolution_m = 0.01;             ///< ranges are rounded to this
  double range_sigma_m = 0.01;            ///< Gaussian range noise before rounding
  double scan_period_s = 0.1;             ///< one scan every this many seconds
  double false_reflective_prob = 0.0005;  ///< per beam on a non-reflective surface
  double dropout_prob = 0.0;              ///< per beam: no echo at all (flagged invalid)

  /// Beam count implied by fov and step (361 for the defaults).
  int32_t beam_count() const;
};

/// The observation-level sensor of the feature simulator (`poleslam featsim`,
/// sim/feature_simulator.hpp; world-file section `features:`). The beam simulator ignores it.
/// Field of view, maximum range, scan period and mount come from LidarConfig.
struct FeatureSensorConfig {
  double sigma_range_m = 0.015;      ///< Gaussian noise of the range to the pole centre
  double sigma_bearing_rad = 0.005;  ///< Gaussian noise of the bearing
  double miss_prob = 0.0;            ///< per pole in view and per scan: not reported
  double clutter_per_scan = 0.0;     ///< Poisson mean of false observations per scan
  double min_range_m = 0.1;          ///< nearer poles are not reported
  bool occlusion = true;             ///< nearer poles and walls hide farther poles
};

/// A yaw-rate sensor (gyro) on the robot (world-file section `gyro:`; docs/simulator.md). Each
/// tick it reads the robot's true mean yaw rate over the tick, including the turn that wheel slip
/// causes (which the encoders do not see), through its own errors. Both simulators use it.
struct GyroConfig {
  bool enabled = false;                     ///< the world has one (the section is present)
  double rate_sigma_radps = 0.002;          ///< white noise of each reading
  double bias_radps = 0.0;                  ///< constant bias, added to every reading
  double bias_walk_radps_per_sqrt_s = 0.0;  ///< random walk of the bias (0: constant)
  double scale_error_rel = 0.0;             ///< reading = (1 + this) * true rate + bias + noise
};

struct WorldConfig {
  std::string name;
  std::vector<Wall> walls;
  std::vector<Pole> poles;
  std::vector<Walker> walkers;
  std::vector<Vec2> path;  ///< waypoints the robot drives through, in order
  bool closed = true;      ///< the path is a loop back to its first waypoint
  int32_t laps = 2;        ///< a closed path is driven this many times (open path: 1)
  double start_theta_rad = 0.0;
  RobotConfig robot;
  LidarConfig lidar;
  FeatureSensorConfig features;
  GyroConfig gyro;
};

/// One simulation tick (control period).
struct SimTick {
  uint64_t stamp_us = 0;  ///< end of this tick; tick k has stamp k * control_period
  double truth_x_m = 0.0, truth_y_m = 0.0, truth_theta_rad = 0.0;  ///< theta wrapped (-pi, pi]
  /// Encoder readings: cumulative measured wheel angle (quantised, with slip) and the increment
  /// since the previous tick. These are what the CAN encoders would report.
  double left_wheel_angle_rad = 0.0, right_wheel_angle_rad = 0.0;
  double left_increment_rad = 0.0, right_increment_rad = 0.0;
  /// Commanded (= true body) velocity during this tick, for twist logs.
  double v_mps = 0.0, omega_radps = 0.0;
  /// The world has a gyro: its reading of this tick's yaw rate (rad/s, CCW positive). It holds
  /// over the tick, so it is stamped at the tick's start, gyro_stamp_us = stamp_us - the
  /// control period (the runtime holds each gyro rate forward from its stamp).
  bool has_gyro = false;
  uint64_t gyro_stamp_us = 0;
  double gyro_radps = 0.0;
  bool has_scan = false;  ///< a scan completed during this tick; see Simulator::scan()
  uint64_t tick = 0;      ///< 1 for the first call of next()
};

class Simulator {
 public:
  /// Copies the world. An invalid world (see validate_world) yields a simulator whose next()
  /// returns false at once.
  Simulator(const WorldConfig& world, uint64_t seed);
  ~Simulator();
  Simulator(Simulator&&) noexcept;
  Simulator& operator=(Simulator&&) noexcept;
  Simulator(const Simulator&) = delete;
  Simulator& operator=(const Simulator&) = delete;

  /// Advances one control period. @return false once the path's last lap is complete (out is
  /// then untouched), when the world is invalid, or on a moved-from simulator (whose other
  /// accessors must not be called).
  bool next(SimTick* out);
  /// The raw scan of the latest tick with has_scan (sensor frame, flags per beam). Beam i is at
  /// start_angle_rad + i * step_rad; kBeamValid|kBeamReflective on reflective hits; beams with
  /// no echo within max_range have kBeamOverRange and range 0.
  const hal::ScanFrame& scan() const;
  const WorldConfig& world() const;

  /// Ground-truth pose of the robot now (after the latest next()).
  void truth_pose(double* x_m, double* y_m, double* theta_rad) const;
  /// Walker centres at the current simulated time (world frame), one per WorldConfig walker.
  std::vector<Vec2> walker_positions() const;
  /// Total path length driven (laps * loop length), metres.
  double path_length_m() const;
  /// Number of ticks so far.
  uint64_t ticks() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Checks a world: finite numbers, >= 2 path points, positive radii/periods/limits, beam count
/// within hal::ScanFrame::kMaxBeams. @return true, or false with *error naming the field.
bool validate_world(const WorldConfig& world, std::string* error);

/// The thesis-like default world: a laboratory hall with 16 poles, driven twice
/// (platform/sim/worlds/lab_hall.yaml, compiled in: no file is read).
WorldConfig default_world();
/// Loads a YAML world file. @return false with *error naming the file, line and field.
bool load_world(const std::string& path, WorldConfig* out, std::string* error);
/// Same from YAML text; `name` is used in error messages in place of a file name.
bool parse_world(const std::string& yaml_text, const std::string& name, WorldConfig* out,
                 std::string* error);

// ---- geometry helpers (exact; also used by tests and tools) ----

/// Distance along the ray origin + t*(cos a, sin a), t > 0, to the first intersection with
/// segment [p, q]; returns a negative value when there is none.
double ray_segment(Vec2 origin, double angle_rad, Vec2 p, Vec2 q);
/// Same for a circle (first entry point; an origin inside the circle hits at its exit point).
double ray_circle(Vec2 origin, double angle_rad, Vec2 centre, double radius_m);

/// Splits a frame's flags into the 0/1 masks reflector extraction takes (estimator::RawScanView
/// reflective / valid). Each array must hold frame.beam_count entries.
void beam_masks(const hal::ScanFrame& frame, uint8_t* reflective, uint8_t* valid);

/// Poles whose centre is within max_range of the scanner, inside its field of view and not
/// hidden by a wall or a nearer pole (walkers ignored), for a robot at (x, y, theta).
int32_t count_visible_poles(const WorldConfig& world, double x_m, double y_m, double theta_rad);

}  // namespace poleslam::sim
