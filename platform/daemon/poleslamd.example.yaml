# poleslamd example configuration (docs/daemon.md). Every key is checked at start-up: an
# unknown key or a bad value stops the daemon with the file, line and key named, before any
# device is opened. Check a file with `poleslamd --config FILE --check`.

lidar:                      # the SICK scanner
  protocol: cola-b          # lms2xx (serial) | cola-a | cola-b (TCP)
  host: 192.168.0.1         # cola-a / cola-b: the scanner's address
  port: 2112                # 2111 for CoLa A on most LMS1xx
  rssi_reflective_threshold: 200  # cola: RSSI at or above which a beam hit a reflector
  # device: /dev/ttyUSB0    # lms2xx: the serial device (baud: 9600, target_baud: 0)
  watchdog_s: 0.5           # no scan and no telegram for this long while streaming: reconnect
  noisy_watchdog_s: 5       # telegrams keep coming but none decodes (line noise): reconnect
                            # only after this long (a reconnect does not clean a noisy line)
  reply_timeout_s: 0.5

encoders:                   # the two CANopen drives
  transport: socketcan      # socketcan | udp (emulated drives, HIL)
  interface: can0
  pairing: sync             # the drives latch their position on SYNC
  produce_sync_period_s: 0  # > 0: this daemon is the SYNC producer
  stale_timeout_s: 0.1      # a wheel silent this long is stale and re-anchored (the gap's
                            # rotation is lost); longer bridges a silence (32-bit positions)
  left:  {node_id: 1, counts_per_rev: 4096, gear_ratio: 1, direction: 1}
  right: {node_id: 2, counts_per_rev: 4096, gear_ratio: 1, direction: -1}

# gyro:                     # optional: a yaw-rate sensor on the same CAN bus (drivers/can_gyro)
#   cob_id: 0x185           # its rate TPDO; not a drive's id
#   rate_bits: 16           # signed little-endian counts at rate_offset (0)
#   rate_lsb_radps: 1.745e-4  # 0.01 deg/s per count
#   direction: 1            # -1 when mounted upside down
#   node_id: 5              # heartbeat 0x705 listened to (0: none)
#   stale_timeout_s: 0.1
#   latency_s: 0.01         # measurement to receipt (its filter delay): stamped this much earlier
# and in filter: gyro_turn: true to turn by it

robot:                      # geometry and scanner mount (filter settings of these names)
  wheel_radius_m: 0.1
  track_width_m: 0.53
  mount_x_m: 0.2
  mount_y_m: 0
  mount_yaw_rad: 0

extraction:                 # reflector extraction from the raw beams
  pole_radius_m: 0.025

filter:                     # every name of `poleslam config` (docs/config.md)
  particles: 1000
  initial_x_m: 0
  initial_y_m: 0
  initial_theta_rad: 0

backend: cpu                # cpu | cuda

runtime:
  motion: per_scan          # per_scan | per_input
  odometry_only_after_s: 0.03 # publish odometry this long after the last publish (PLC pose
                              # at the encoder rate; 0.3: only when scans stop)
  max_odometry_gap_s: 0.1     # scans are held while no wheel increment came for this long

modbus:                     # the pose server for the PLC (docs/modbus.md)
  enabled: true
  bind_address: 0.0.0.0
  port: 502
  word_order: ABCD
  fault_hold_s: 1.0         # a fault bit stays set this long after the fault was counted

map:
  file: /var/lib/poleslam/site.map   # saved on Modbus "save map", SIGUSR1 and shutdown
  save_period_s: 30         # and this often (0: never), so that a killed daemon leaves a map

logging:
  status_period_s: 10       # a health line (JSON) on stdout this often
  # trajectory: /var/lib/poleslam/trajectory.tum

start:
  mode: slam                # slam: map and localise; localise: on a saved map, fixed
  # map_file: /var/lib/poleslam/site.map   # localise: the saved map (read and checked at start)
  # global: false           # localise: true = unknown start pose; false = from filter.initial_*
                            # (or the PLC's "reset at pose" command)
