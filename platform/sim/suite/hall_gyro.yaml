# Suite world (docs/eval.md, "A gyro"): hall_irregular.yaml with a calibrated MEMS yaw-rate
# sensor, one reading per 20 ms tick, 2 mrad/s white noise, no bias. The walls, poles, path and
# sensors are hall_irregular's, and the seed gives the same slip and sensor draws, so a run here
# against one there measures the gyro alone. The filter uses it with --param gyro_turn=true.
name: hall_gyro
laps: 2
start_theta_rad: -0.0454
robot:
  wheel_radius_m: 0.10
  track_width_m: 0.53
  max_speed_mps: 0.5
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
gyro:                             # calibrated MEMS gyro: white noise only
  rate_sigma_radps: 0.002
  bias_radps: 0.0
features:                         # feature simulator: the issue's sensor
  sigma_range_m: 0.015
  sigma_bearing_rad: 0.005
  miss_prob: 0.08
  clutter_per_scan: 0.05
  occlusion: true
walls:
  - [0, 0, 24, 0]
  - [24, 0, 24, 16]
  - [24, 16, 0, 16]
  - [0, 16, 0, 0]
poles:
  - [2.01, 1.82]
  - [4.77, 1.41]
  - [8.66, 1.5]
  - [14.67, 0.8]
  - [17.54, 2.1]
  - [22.57, 0.87]
  - [1.03, 8.59]
  - [6.32, 6.68]
  - [9.08, 7.03]
  - [13.6, 7.18]
  - [18.44, 8.52]
  - [21.56, 8.45]
  - [0.8, 13.83]
  - [5.9, 15.2]
  - [10.27, 15.2]
  - [14.36, 14.24]
  - [18.08, 15.2]
  - [21.02, 14.79]
walkers:
  - {a: [12.0, 0.6], b: [12.0, 15.4], speed_mps: 0.8, radius_m: 0.25, phase_s: 0.0}
path:
  - [4, 3]
  - [15, 2.5]
  - [20, 5]
  - [20.5, 11]
  - [14, 13]
  - [8, 12]
  - [3.5, 9]
