#include "pipeline/sim_setup.hpp"

namespace poleslam::pipeline {

estimator::FilterConfig filter_config_for_world(const sim::WorldConfig& w) {
  estimator::FilterConfig c;
  c.geometry.wheel_radius_m = static_cast<float>(w.robot.wheel_radius_m);
  c.geometry.track_width_m = static_cast<float>(w.robot.track_width_m);
  c.sensor.max_range_m = static_cast<float>(w.lidar.max_range_m);
  c.sensor.fov_rad = static_cast<float>(w.lidar.fov_rad);
  c.sensor.mount_x_m = static_cast<float>(w.lidar.mount_x_m);
  c.sensor.mount_y_m = static_cast<float>(w.lidar.mount_y_m);
  c.sensor.mount_yaw_rad = static_cast<float>(w.lidar.mount_yaw_rad);
  return c;
}

estimator::ReflectorConfig reflector_config_for_world(const sim::WorldConfig& w) {
  estimator::ReflectorConfig r;
  r.max_range_m = static_cast<float>(w.lidar.max_range_m);
  if (!w.poles.empty()) r.pole_radius_m = static_cast<float>(w.poles.front().radius_m);
  return r;
}

}  // namespace poleslam::pipeline
