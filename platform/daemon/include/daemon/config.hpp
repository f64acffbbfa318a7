// platform/daemon/config.hpp: the configuration of `poleslamd` (docs/daemon.md), read from one
// YAML file with a section per device and the filter's `filter:` mapping (the same names as
// `--param`, through platform/settings).
//
// Reading is strict: an unknown key, a value of the wrong type or out of range, a key missing
// for the chosen protocol or transport, or a start option this build cannot do is an error that
// names the file, line, column and the key ("robot.yaml:7:3: lidar.port: expected an integer in
// [1, 65535], got 'x'"). Nothing here opens a device: the daemon reports config errors before it
// touches one.
//
// Host code: allocates; single-threaded.
#pragma once

#include <cstdint>
#include <string>

#include "can_encoder/can_wheel_encoder.hpp"
#include "can_gyro/gyro_decoder.hpp"
#include "estimator/config.hpp"
#include "estimator/reflector_extraction.hpp"
#include "mapio/map_file.hpp"
#include "modbus_server/pose_server.hpp"
#include "runtime/runtime.hpp"
#include "sick_lidar/scanner.hpp"

namespace poleslam::daemon {

enum class LidarProtocol : uint8_t { kLms2xx, kColaA, kColaB };
enum class CanTransport : uint8_t { kSocketCan, kUdp };

struct LidarSettings {
  LidarProtocol protocol = LidarProtocol::kColaB;
  std::string device;        ///< lms2xx: serial device path
  uint32_t baud = 9600;      ///< lms2xx: the device's power-on line speed
  uint32_t target_baud = 0;  ///< lms2xx: switch to this speed after the probe (0: never)
  std::string host;          ///< cola: scanner address
  uint16_t port = 2112;      ///< cola: scanner TCP port
  bool login = false;        ///< cola: SetAccessMode before streaming
  /// cola: beams whose RSSI is at least this are reflective (the scanner's reflector channel;
  /// the scale is the device's). Required for CoLa: 0 would mark nothing reflective.
  uint16_t rssi_reflective_threshold = 0;
  drivers::sick::AdapterTiming timing;
};

struct EncoderSettings {
  CanTransport transport = CanTransport::kSocketCan;
  std::string interface = "can0";          ///< socketcan
  std::string bind_address = "127.0.0.1";  ///< udp
  uint16_t bind_port = 0;
  std::string peer_address = "127.0.0.1";
  uint16_t peer_port = 0;
  drivers::can_encoder::AdapterConfig adapter;
};

/// The `gyro:` section: a yaw-rate sensor on the encoders' CAN bus (drivers/can_gyro). Its
/// readings go to the runtime, which turns by them when filter.gyro_turn is on.
struct GyroSettings {
  bool enabled = false;  ///< the section is present
  drivers::can_gyro::Config decoder;
};

struct ModbusSettings {
  bool enabled = true;
  platform::modbus::ServerConfig server;
};

/// The `start` section: SLAM from the configured pose, or localisation on a saved map.
struct StartSettings {
  bool localise = false;  ///< start.mode: localise
  /// start.global: unknown start pose (global localisation over the map); false: tracking from
  /// the filter's initial_* pose (or the pose a Modbus "reset at pose" gives).
  bool global = false;
  std::string map_file;  ///< start.map_file: the saved map (required with localise)
  mapio::PoleMap map;    ///< its content, read and checked (CRC, values) by the config reader
};

struct DaemonConfig {
  std::string file;  ///< where it was read from
  LidarSettings lidar;
  EncoderSettings encoders;
  GyroSettings gyro;
  estimator::FilterConfig filter;
  estimator::ReflectorConfig extraction;
  std::string backend = "cpu";  ///< cpu | cuda
  runtime::RuntimeConfig runtime;
  /// runtime.max_odometry_gap_s: a scan that arrives when the newest wheel increment is older
  /// than this is held back (counted, not applied): the filter would take the robot for standing
  /// still. Drives send their positions at every SYNC even at rest, so a gap means lost
  /// odometry. 0: never hold.
  uint32_t max_odometry_gap_us = 100000;
  ModbusSettings modbus;
  std::string map_file;  ///< map.file: saved on command, SIGUSR1 and shutdown ("" = nowhere)
  /// map.save_period_s: the map is also saved this often (0: never), so that a daemon killed
  /// without warning leaves a recent map for the next start.
  double map_save_period_s = 0.0;
  StartSettings start;
  std::string trajectory;  ///< logging.trajectory: TUM file of every published pose ("" = none)
  double status_period_s = 10.0;  ///< logging.status_period_s: health line period (0: only at exit)
  double fault_hold_s = 1.0;      ///< modbus.fault_hold_s: fault bits stay set this long
};

/// Reads and checks `path`. @return false with *error naming file:line:column and the key.
bool load_config(const std::string& path, DaemonConfig* out, std::string* error);
/// The same from text (`name` is used in errors).
bool parse_config(const std::string& text, const std::string& name, DaemonConfig* out,
                  std::string* error);

const char* to_string(LidarProtocol p);

}  // namespace poleslam::daemon
