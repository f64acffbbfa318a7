# Suite world: the scanner mount and wheel errors alone (docs/eval.md). An 18 m x 14 m hall,
# 15 poles on a jittered 5 x 3 grid, a 38 m pentagon driven twice at 0.5 m/s. Scanner 0.49 m
# ahead of the axle centre, 1.5 % slip per tick, and wheels whose true radii differ from the
# nominal one (+0.5 % both, left/right mismatch 0.4 %: a calibration error the filter does not
# know). Clean sensor otherwise: no misses, no clutter.
name: offset_slip
laps: 2
start_theta_rad: 0.0
robot:
  wheel_radius_m: 0.10
  track_width_m: 0.53
  max_speed_mps: 0.5
  slip_sigma_rel: 0.015
  wheel_radius_error_rel: 0.005
  wheel_radius_diff_rel: 0.004
lidar:
  mount_x_m: 0.49
  mount_y_m: 0.0
  mount_yaw_rad: 0.0
  fov_deg: 180
  step_deg: 0.5
  max_range_m: 8.0
  range_sigma_m: 0.01
features:
  sigma_range_m: 0.01
  sigma_bearing_rad: 0.003
  miss_prob: 0.0
  clutter_per_scan: 0.0
walls:
  - [0, 0, 18, 0]
  - [18, 0, 18, 14]
  - [18, 14, 0, 14]
  - [0, 14, 0, 0]
poles:
  - [1.37, 1.89]
  - [6.37, 0.8]
  - [9.84, 1.44]
  - [14.16, 1.17]
  - [17.2, 0.8]
  - [0.8, 7.11]
  - [4.59, 6.16]
  - [10.21, 7.43]
  - [13.58, 7.5]
  - [16.27, 6.13]
  - [1.32, 12.91]
  - [5.89, 13.2]
  - [9.37, 12.96]
  - [13.63, 13.2]
  - [17.2, 12.76]
path:
  - [3.5, 3]
  - [14.5, 3]
  - [15, 10.5]
  - [9, 11.2]
  - [3, 10]
