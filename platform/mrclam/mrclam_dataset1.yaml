# PoleSLAM filter settings for the UTIAS MRCLAM Dataset 1 (any robot; measured on Robot 1).
# The MRCLAM adapter (`poleslam replay --format mrclam`) applies them as a log's param lines
# (so --param wins); the same file works with --config. Every value below is a measurement by
#   poleslam mrclam-stats ../shared/data/utias_mrclam/MRCLAM_Dataset1 --robot 1
# against the ground truth, not a result of tuning the filter; docs/mrclam.md has the tables and
# the reasoning.
filter:
  # Camera detections against the truth (4771 landmark detections, the 2.5 % beyond 5 robust sd
  # left out): range sd 0.114 m overall, growing with the range (0.068 m at 1-2 m, 0.16 m at
  # 4-6 m; a camera ranges from the barcode's apparent size): the least-squares line over the
  # range bins with 30 or more detections is 0.038 m + 0.023 x range. Bearing sd 0.029 rad,
  # independent of the range.
  sigma_range_m: 0.038
  sigma_range_rel: 0.023
  sigma_bearing_rad: 0.029
  # The camera is aligned with the robot body frame (the data set's documentation); fitting its
  # pose on the robot to the detections gives x -1.8 mm, y -1.6 mm, yaw +0.005 rad: zero.
  mount_x_m: 0.0
  mount_y_m: 0.0
  mount_yaw_rad: 0.0
  # Detections span 0.87-9.3 m (all robots); landmarks closer than 1 m are never detected.
  # Beyond 6 m fewer than 7 % of the landmarks in view are detected (2 % of all detections).
  min_range_m: 0.8
  max_range_m: 6.0
  # |bearing| <= 0.59 rad; detection falls from ~44 % to 11 % of landmarks in view beyond 0.5 rad.
  fov_rad: 1.2
  # Twist noise of the filter's model (sigma per input, held over the input's dt) fitted by
  # maximum likelihood to the dead-reckoning errors over 20 s windows at this data's input rate
  # (effective input period sum(dt^2)/sum(dt) = 19.4 ms); the absolute terms are the defaults,
  # held fixed in the fit. At another input rate scale the relative terms by sqrt(19.4 ms / dt).
  twist_v_rel: 2.1
  twist_v_abs_mps: 0.01
  twist_w_rel: 1.1
  twist_w_per_v_rad_per_m: 2.4
  twist_w_abs_radps: 0.005
