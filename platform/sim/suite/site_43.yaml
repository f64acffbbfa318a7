# Suite world: an open site of 43 poles over 42 m x 33 m (docs/eval.md), more than the 20
# landmark slots of a particle. The poles stand along an irregular 107 m loop, alternating sides
# about every 2.4 m, 1.5-3.5 m off the path (>= 2.2 m apart); the loop is driven twice at 0.8
# m/s, so every area is left and seen again 107 m later, long after its poles have left a
# 20-slot map. 1-6 poles in view (mean 3.4). No walls. The issue's conditions.
name: site_43
laps: 2
start_theta_rad: -0.0666
robot:
  wheel_radius_m: 0.10
  track_width_m: 0.53
  max_speed_mps: 0.8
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
features:                         # feature simulator: the issue's sensor
  sigma_range_m: 0.015
  sigma_bearing_rad: 0.005
  miss_prob: 0.08
  clutter_per_scan: 0.05
  occlusion: true
poles:
  - [8.22, 1.55]
  - [10.65, 6.58]
  - [12.35, 2.77]
  - [14.51, 6.18]
  - [16.56, 0.74]
  - [19.52, 6.29]
  - [22.25, 1.53]
  - [23.48, 6.43]
  - [27.07, 2.72]
  - [28.13, 7.42]
  - [31.16, 2.9]
  - [31.85, 9.35]
  - [35.99, 7.16]
  - [33.91, 11.3]
  - [39.07, 11.22]
  - [37.05, 15.18]
  - [42.17, 14.13]
  - [36.97, 17.4]
  - [41.28, 21.05]
  - [34.99, 21.56]
  - [39.84, 25.7]
  - [33.48, 26.07]
  - [34.32, 29.63]
  - [30.48, 25.58]
  - [29.71, 31.41]
  - [25.44, 27.17]
  - [25.16, 32.53]
  - [22.9, 29.15]
  - [19.29, 32.7]
  - [18.44, 26.01]
  - [14.94, 30.69]
  - [9.94, 25.84]
  - [15.39, 25.89]
  - [11.38, 22.16]
  - [16.41, 21.98]
  - [15.38, 15.5]
  - [11.48, 18.39]
  - [11.21, 13.88]
  - [7.04, 17.38]
  - [7.28, 11.09]
  - [3.67, 11.64]
  - [7.41, 8.36]
  - [2.67, 6.89]
path:
  - [5, 5]
  - [20, 4]
  - [34, 7]
  - [40, 16]
  - [36, 27]
  - [24, 31]
  - [12, 28]
  - [16, 18]
  - [6, 14]
