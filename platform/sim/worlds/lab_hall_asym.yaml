# platform/sim/worlds/lab_hall.yaml with two poles moved so that no half turn maps the site onto
# itself (docs/localisation.md, "The default world is symmetric"): pole 2 from (5, 1.5) to
# (6, 1.5), pole 16 from (12, 6) to (12, 5). The world of the global-localisation figures.
name: lab_hall_asym
laps: 2
start_theta_rad: 0.0

robot:
  wheel_radius_m: 0.10
  track_width_m: 0.53
  max_speed_mps: 0.5
  max_yaw_rate_radps: 0.8
  max_accel_mps2: 0.5
  max_yaw_accel_radps2: 2.0
  lookahead_m: 0.8
  control_period_s: 0.02          # 50 Hz encoder ticks
  encoder_counts_per_rev: 4096
  slip_sigma_rel: 0.01            # per-tick slip noise, relative to the wheel rotation
  wheel_radius_error_rel: 0.0     # systematic calibration error (both wheels)
  wheel_radius_diff_rel: 0.0      # left/right radius mismatch

lidar:
  mount_x_m: 0.20                 # scanner ahead of the axle centre
  mount_y_m: 0.0
  mount_yaw_rad: 0.0
  fov_deg: 180
  step_deg: 0.5                   # 361 beams
  max_range_m: 8.0
  resolution_m: 0.01
  range_sigma_m: 0.01
  scan_period_s: 0.1              # 10 scans per second
  false_reflective_prob: 0.0005   # per beam on a wall or a person (~0.2 per scan)
  dropout_prob: 0.0

# Outer walls of the hall: [x1, y1, x2, y2].
walls:
  - [0, 0, 20, 0]
  - [20, 0, 20, 12]
  - [20, 12, 0, 12]
  - [0, 12, 0, 0]

# Poles: id, centre. Radius 0.025 m unless radius_m is given. All at least 1.5 m apart and
# 1.5 m from the path.
poles:
  - {id: 1, x: 1.3, y: 1.5}
  - {id: 2, x: 6.0, y: 1.5}
  - {id: 3, x: 9.0, y: 1.5}
  - {id: 4, x: 13.0, y: 1.5}
  - {id: 5, x: 18.7, y: 1.5}
  - {id: 6, x: 18.7, y: 4.5}
  - {id: 7, x: 18.7, y: 7.5}
  - {id: 8, x: 18.7, y: 10.5}
  - {id: 9, x: 15.0, y: 10.5}
  - {id: 10, x: 11.0, y: 10.5}
  - {id: 11, x: 7.0, y: 10.5}
  - {id: 12, x: 1.3, y: 10.5}
  - {id: 13, x: 1.3, y: 7.5}
  - {id: 14, x: 1.3, y: 4.5}
  - {id: 15, x: 8.0, y: 6.0}
  - {id: 16, x: 12.0, y: 5.0}

# People walking back and forth between a and b (they occlude poles; the robot ignores them).
walkers:
  - {a: [10.0, 0.6], b: [10.0, 11.4], speed_mps: 0.8, radius_m: 0.25, phase_s: 0.0}
  - {a: [4.0, 7.2], b: [16.0, 7.2], speed_mps: 1.0, radius_m: 0.25, phase_s: 6.0}

# The loop (counter-clockwise, corners chamfered); the robot starts at the first waypoint.
path:
  - [4.0, 3.0]
  - [16.0, 3.0]
  - [17.0, 4.0]
  - [17.0, 8.0]
  - [16.0, 9.0]
  - [4.0, 9.0]
  - [3.0, 8.0]
  - [3.0, 4.0]
