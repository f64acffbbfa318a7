# Suite world (docs/eval.md, "A gyro"): corridor_60m.yaml with an uncalibrated yaw-rate sensor:
# 2 mrad/s white noise, a 1 mrad/s bias the robot never stands still long enough to learn, a
# bias random walk of 0.1 mrad/s per root second and a 0.5 % scale error. Everything else is
# corridor_60m's, with the same draws per seed. The filter uses it with --param gyro_turn=true.
name: corridor_gyro
laps: 1
start_theta_rad: 0.0
robot:
  wheel_radius_m: 0.10
  track_width_m: 0.53
  max_speed_mps: 0.6
  slip_sigma_rel: 0.015           # 1.5 % per-tick wheel slip (the issue's worlds)
lidar:
  mount_x_m: 0.49                 # the scanner 0.49 m ahead of the axle centre
  mount_y_m: 0.0
  mount_yaw_rad: 0.0
  fov_deg: 180
  step_deg: 0.5
  max_range_m: 8.0
  range_sigma_m: 0.01             # beam simulator: per-beam range noise
  false_reflective_prob: 0.0005
gyro:                             # uncalibrated MEMS gyro
  rate_sigma_radps: 0.002
  bias_radps: 0.001
  bias_walk_radps_per_sqrt_s: 0.0001
  scale_error_rel: 0.005
features:                         # feature simulator: the issue's sensor
  sigma_range_m: 0.015
  sigma_bearing_rad: 0.005
  miss_prob: 0.08
  clutter_per_scan: 0.05
  occlusion: true
walls:
  - [0, 0, 60, 0]
  - [60, 0, 60, 3.5]
  - [60, 3.5, 0, 3.5]
  - [0, 3.5, 0, 0]
poles:
  - [0.79, 0.3]
  - [7.58, 0.3]
  - [15.18, 0.3]
  - [21.49, 0.3]
  - [29.04, 0.3]
  - [35.84, 0.3]
  - [42.47, 0.3]
  - [50.01, 0.3]
  - [56.44, 0.3]
  - [4.42, 3.2]
  - [10.98, 3.2]
  - [18.01, 3.2]
  - [25.41, 3.2]
  - [32.89, 3.2]
  - [39.05, 3.2]
  - [46.17, 3.2]
  - [53.65, 3.2]
  - [59.2, 3.2]
path:
  - [2, 1.35]
  - [58, 1.35]
  - [58, 2.15]
  - [2, 2.15]
