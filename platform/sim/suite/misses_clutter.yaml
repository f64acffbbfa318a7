# Suite world: missed detections and clutter alone (docs/eval.md; feature simulator). An
# L-shaped hall (26 m x 10 m and 12 m x 20 m), 19 poles on a jittered grid, an L-shaped 68 m
# loop driven twice at 0.5 m/s, scanner at the robot centre, 1 % slip. Each pole in view is
# missed with probability 0.08 and every scan carries Poisson(0.05) false observations, the
# issue's rates; the sensor noise is the issue's (1.5 cm, 5 mrad).
name: misses_clutter
laps: 2
start_theta_rad: 0.0
robot:
  wheel_radius_m: 0.10
  track_width_m: 0.53
  max_speed_mps: 0.5
  slip_sigma_rel: 0.01
lidar:
  mount_x_m: 0.0
  mount_y_m: 0.0
  mount_yaw_rad: 0.0
  fov_deg: 180
  max_range_m: 8.0
features:
  sigma_range_m: 0.015
  sigma_bearing_rad: 0.005
  miss_prob: 0.08
  clutter_per_scan: 0.05
  occlusion: true
walls:
  - [0, 0, 26, 0]
  - [26, 0, 26, 10]
  - [26, 10, 12, 10]
  - [12, 10, 12, 20]
  - [12, 20, 0, 20]
  - [0, 20, 0, 0]
poles:
  - [0.8, 1.01]
  - [7.67, 1.73]
  - [13.59, 0.83]
  - [19.05, 0.8]
  - [25.2, 1.77]
  - [0.8, 5.58]
  - [8.24, 4.29]
  - [14.16, 5.44]
  - [20.34, 4.76]
  - [24.38, 5.58]
  - [1.36, 9.97]
  - [7.54, 9.68]
  - [13.2, 8.26]
  - [19.05, 8.97]
  - [24.76, 9.01]
  - [1.79, 13.2]
  - [6.73, 13.68]
  - [1.9, 19.2]
  - [7.62, 18.25]
path:
  - [3, 3]
  - [23, 3]
  - [23, 7]
  - [9, 7]
  - [9, 17]
  - [3, 17]
