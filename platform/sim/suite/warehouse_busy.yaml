# Suite world: a busy warehouse (docs/eval.md; beam simulator). 26 m x 18 m with a double rack
# block in the middle (x 7-19, y 7-11) that hides the poles behind it; 20 poles on the outer
# walls and the rack faces; a 58 m ring round the rack driven twice at 0.8 m/s. Five people walk
# the aisles and cross the ring (they occlude poles and walls), 1 m reflective safety strips on
# the rack ends (as in worlds/warehouse.yaml), and a high rate of false reflective returns
# (0.003 per beam, ~1 per scan before extraction). Seen edge-on from the ring, or cut by a
# walker, a strip looked like a pole to reflector extraction until its standout test (a pole
# stands in front of what lies beside it; docs/eval.md). Measured on seeds 1-2: 2.2 true
# and 0.85 false observations per scan, a quarter of the false ones at the two strips (on main
# b3c3501 the filter gave 1-4 cm pose RMSE on seeds 1-3 without the strips, 1.5-2.2 m with).
name: warehouse_busy
laps: 2
start_theta_rad: 0.0
robot:
  wheel_radius_m: 0.10
  track_width_m: 0.53
  max_speed_mps: 0.8
  slip_sigma_rel: 0.01
lidar:
  mount_x_m: 0.2
  mount_y_m: 0.0
  mount_yaw_rad: 0.0
  fov_deg: 180
  step_deg: 0.5
  max_range_m: 8.0
  range_sigma_m: 0.01
  false_reflective_prob: 0.003
walls:
  - [0, 0, 26, 0]
  - [26, 0, 26, 18]
  - [26, 18, 0, 18]
  - [0, 18, 0, 0]
  # the rack block
  - [7, 7, 19, 7]
  - [19, 7, 19, 11]
  - [19, 11, 7, 11]
  - [7, 11, 7, 7]
  # reflective safety strips on the rack ends, 2 cm proud of the face
  - {a: [6.98, 8.5], b: [6.98, 9.5], reflective: true}
  - {a: [19.02, 8.5], b: [19.02, 9.5], reflective: true}
poles:
  - [3.0, 1.2]
  - [8.0, 1.2]
  - [13.0, 1.2]
  - [18.0, 1.2]
  - [23.0, 1.2]
  - [3.0, 16.8]
  - [8.0, 16.8]
  - [13.0, 16.8]
  - [18.0, 16.8]
  - [23.0, 16.8]
  - [9.0, 6.7]
  - [13.0, 6.7]
  - [17.0, 6.7]
  - [9.0, 11.3]
  - [13.0, 11.3]
  - [17.0, 11.3]
  - [1.2, 6.5]
  - [1.2, 11.5]
  - [24.8, 6.5]
  - [24.8, 11.5]
walkers:
  - {a: [4.0, 2.6], b: [22.0, 2.6], speed_mps: 1.0, radius_m: 0.25, phase_s: 0.0}
  - {a: [22.0, 15.4], b: [4.0, 15.4], speed_mps: 0.9, radius_m: 0.25, phase_s: 5.0}
  - {a: [21.0, 2.0], b: [21.0, 16.0], speed_mps: 0.8, radius_m: 0.25, phase_s: 11.0}
  - {a: [5.0, 2.0], b: [5.0, 16.0], speed_mps: 0.7, radius_m: 0.25, phase_s: 2.0}
  - {a: [13.0, 3.0], b: [13.0, 15.0], speed_mps: 1.2, radius_m: 0.25, phase_s: 7.0}
path:
  - [3.5, 4.0]
  - [22.5, 4.0]
  - [22.5, 14.0]
  - [3.5, 14.0]
