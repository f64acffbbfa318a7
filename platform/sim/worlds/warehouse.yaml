# A larger world: a warehouse hall, 40 m x 30 m, two rack blocks in the middle, 54 poles,
# five people walking and a reflective strip on the south wall (a hard case: a long reflective
# surface that reflector extraction must reject). Format: docs/simulator.md.
name: warehouse
laps: 2
start_theta_rad: 0.0

robot:
  wheel_radius_m: 0.10
  track_width_m: 0.53
  max_speed_mps: 0.8
  max_yaw_rate_radps: 0.8
  lookahead_m: 1.0
  control_period_s: 0.02
  encoder_counts_per_rev: 4096
  slip_sigma_rel: 0.01

lidar:
  mount_x_m: 0.20
  fov_deg: 180
  step_deg: 0.5
  max_range_m: 8.0
  resolution_m: 0.01
  range_sigma_m: 0.01
  scan_period_s: 0.1
  false_reflective_prob: 0.0005

walls:
  # hall
  - [0, 0, 40, 0]
  - [40, 0, 40, 30]
  - [40, 30, 0, 30]
  - [0, 30, 0, 0]
  # rack block 1 (x 10..30, y 11..13)
  - [10, 11, 30, 11]
  - [30, 11, 30, 13]
  - [30, 13, 10, 13]
  - [10, 13, 10, 11]
  # rack block 2 (x 10..30, y 17..19)
  - [10, 17, 30, 17]
  - [30, 17, 30, 19]
  - [30, 19, 10, 19]
  - [10, 19, 10, 17]
  # reflective safety strip on the south wall, 1 m long
  - {a: [20.0, 0.02], b: [21.0, 0.02], reflective: true}

poles:
  - {id: 1, x: 4.0, y: 2.5}
  - {id: 2, x: 8.0, y: 2.5}
  - {id: 3, x: 12.0, y: 2.5}
  - {id: 4, x: 16.0, y: 2.5}
  - {id: 5, x: 20.0, y: 2.5}
  - {id: 6, x: 24.0, y: 2.5}
  - {id: 7, x: 28.0, y: 2.5}
  - {id: 8, x: 32.0, y: 2.5}
  - {id: 9, x: 36.0, y: 2.5}
  - {id: 10, x: 4.0, y: 27.5}
  - {id: 11, x: 8.0, y: 27.5}
  - {id: 12, x: 12.0, y: 27.5}
  - {id: 13, x: 16.0, y: 27.5}
  - {id: 14, x: 20.0, y: 27.5}
  - {id: 15, x: 24.0, y: 27.5}
  - {id: 16, x: 28.0, y: 27.5}
  - {id: 17, x: 32.0, y: 27.5}
  - {id: 18, x: 36.0, y: 27.5}
  - {id: 19, x: 2.5, y: 6.0}
  - {id: 20, x: 2.5, y: 10.0}
  - {id: 21, x: 2.5, y: 14.0}
  - {id: 22, x: 2.5, y: 18.0}
  - {id: 23, x: 2.5, y: 22.0}
  - {id: 24, x: 2.5, y: 26.0}
  - {id: 25, x: 37.5, y: 6.0}
  - {id: 26, x: 37.5, y: 10.0}
  - {id: 27, x: 37.5, y: 14.0}
  - {id: 28, x: 37.5, y: 18.0}
  - {id: 29, x: 37.5, y: 22.0}
  - {id: 30, x: 37.5, y: 26.0}
  - {id: 31, x: 6.0, y: 8.0}
  - {id: 32, x: 11.0, y: 8.0}
  - {id: 33, x: 17.0, y: 8.0}
  - {id: 34, x: 23.0, y: 8.0}
  - {id: 35, x: 29.0, y: 8.0}
  - {id: 36, x: 34.0, y: 8.0}
  - {id: 37, x: 6.0, y: 22.0}
  - {id: 38, x: 11.0, y: 22.0}
  - {id: 39, x: 17.0, y: 22.0}
  - {id: 40, x: 23.0, y: 22.0}
  - {id: 41, x: 29.0, y: 22.0}
  - {id: 42, x: 34.0, y: 22.0}
  - {id: 43, x: 8.0, y: 15.0}
  - {id: 44, x: 32.0, y: 15.0}
  - {id: 45, x: 13.0, y: 10.5}
  - {id: 46, x: 19.0, y: 10.5}
  - {id: 47, x: 25.0, y: 10.5}
  - {id: 48, x: 15.0, y: 19.5}
  - {id: 49, x: 21.0, y: 19.5}
  - {id: 50, x: 27.0, y: 19.5}
  - {id: 51, x: 33.0, y: 11.5}
  - {id: 52, x: 33.0, y: 18.5}
  - {id: 53, x: 7.0, y: 11.5}
  - {id: 54, x: 7.0, y: 18.5}

walkers:
  - {a: [20.0, 1.0], b: [20.0, 10.5], speed_mps: 1.0, radius_m: 0.25, phase_s: 0.0}
  - {a: [6.0, 15.0], b: [34.0, 15.0], speed_mps: 1.2, radius_m: 0.25, phase_s: 3.0}
  - {a: [3.5, 3.5], b: [3.5, 26.5], speed_mps: 0.9, radius_m: 0.25, phase_s: 10.0}
  - {a: [10.0, 26.5], b: [30.0, 26.5], speed_mps: 1.1, radius_m: 0.25, phase_s: 20.0}
  - {a: [36.5, 4.0], b: [36.5, 26.0], speed_mps: 0.8, radius_m: 0.25, phase_s: 5.0}

path:
  - [6.0, 5.0]
  - [34.0, 5.0]
  - [35.0, 6.0]
  - [35.0, 24.0]
  - [34.0, 25.0]
  - [6.0, 25.0]
  - [5.0, 24.0]
  - [5.0, 6.0]
