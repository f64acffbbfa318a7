// platform/sim/simulator.hpp: the 2D world simulator (a differential-drive robot among walls,
// reflective poles and walking people) that knows ground truth.
//
// Host tooling: used by `poleslam sim`, the device emulators (SICK, CAN) and modbus-serve.
// Deterministic: the same WorldConfig and seed give the same ticks, bit for bit.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "hal/scan_frame.hpp"

namespace poleslam::sim {

struct Vec2 {
  double x_m = 0.0;
  double y_m = 0.0;
};

struct Wall {
  Vec2 a, b;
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
};

struct RobotConfig {
  double wheel_radius_m = 0.10;
  double track_width_m = 0.53;
  double max_speed_mps = 0.5;
  double max_yaw_rate_radps = 0.8;
  double control_period_s = 0.02;       ///< simulation / encoder tick (50 Hz)
  double encoder_counts_per_rev = 4096; ///< quantisation of the wheel angle
  double slip_sigma_rel = 0.01;         ///< per-tick wheel slip noise, relative to rotation
  double wheel_radius_error_rel = 0.0;  ///< systematic radius error (calibration mismatch)
};

struct LidarConfig {
  double mount_x_m = 0.20;   ///< scanner origin in the robot frame
  double mount_y_m = 0.0;
  double mount_yaw_rad = 0.0;
  double fov_rad = 3.14159265358979;    ///< 180 deg
  double step_rad = 0.00872664625997;   ///< 0.5 deg -> 361 beams
  double max_range_m = 8.0;
  double resolution_m = 0.01;
  double range_sigma_m = 0.01;
  double scan_period_s = 0.1;           ///< one scan every this many seconds
  double false_reflective_prob = 0.002; ///< per beam on a non-reflective surface
};

struct WorldConfig {
  std::string name;
  std::vector<Wall> walls;
  std::vector<Pole> poles;
  std::vector<Walker> walkers;
  std::vector<Vec2> path;    ///< waypoints the robot drives through, in order
  int32_t laps = 2;          ///< the path is driven this many times (closed loop)
  double start_theta_rad = 0.0;
  RobotConfig robot;
  LidarConfig lidar;
};

/// One simulation tick (control period).
struct SimTick {
  uint64_t stamp_us = 0;
  double truth_x_m = 0.0, truth_y_m = 0.0, truth_theta_rad = 0.0;
  /// Encoder readings: cumulative measured wheel angle (quantised, with slip) and the increment
  /// since the previous tick. These are what the CAN encoders would report.
  double left_wheel_angle_rad = 0.0, right_wheel_angle_rad = 0.0;
  double left_increment_rad = 0.0, right_increment_rad = 0.0;
  bool has_scan = false;     ///< a scan completed during this tick; see Simulator::scan()
};

class Simulator {
 public:
  Simulator(const WorldConfig& world, uint64_t seed);
  /// Advances one control period. @return false once the path's last lap is complete.
  bool next(SimTick* out);
  /// The raw scan of the latest tick with has_scan (sensor frame, flags per beam).
  const hal::ScanFrame& scan() const;
  const WorldConfig& world() const;
};

/// The thesis-like default world: a laboratory hall with 16 poles, driven twice.
WorldConfig default_world();
/// Loads a YAML world file. @return false with *error naming the file, line and field.
bool load_world(const std::string& path, WorldConfig* out, std::string* error);

}  // namespace poleslam::sim
