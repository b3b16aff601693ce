# MORF hardware: 18 Dynamixel X-series servos on one Protocol 2.0 bus (USB serial adapter).
# Read by the dynamixel_bridge crate (HardwareConfig), validated before the port is opened.
#
# Units: joint angles in rad, in the URDF's joint convention (what joint_states and
# joint_trajectory carry); speeds in rad/s; watchdog times in ms; return delay in us.
#
# Before the first run on a robot:
#   * set every servo (Dynamixel Wizard) to the ID below, Baud Rate 1 Mbps (register 8 = 3);
#     the bridge checks IDs and model by ping but never changes ID or baud rate;
#   * set the USB adapter's latency timer to 1 ms
#     (echo 1 > /sys/bus/usb-serial/devices/ttyUSB0/latency_timer), as the authors did;
#   * CALIBRATE direction and zero_offset_ticks per servo: put the joint at its zero (URDF
#     pose 0 rad), read Present Position, zero_offset_ticks = reading - 2048; direction = -1
#     if the servo's ticks decrease when the joint angle increases. The values shipped here
#     (direction 1, offset 0) are placeholders for an uncalibrated robot.
#
# Joint limits: the real robot's limiter (tighter than simulation), from the authors' code:
#   CF -5..130 deg, FT -80..0 deg, TC front -110..22 deg (left) / -22..110 deg (right,
#   mirrored: left-side coxa angles are sign-flipped), TC middle -22..22 deg.
#   TC hind is not published: taken as the fore-aft mirror of the front legs
#   (left -22..110, right -110..22). Check these signs against the URDF's TC axes.
# FT EXCEPTION (decided by the lead): FT is widened to -175..0 deg (-3.054326..0 rad), the
#   URDF's and the simulation's range. The published -80..0 deg limiter cannot hold the
#   pose every policy is trained from (robots/morf/robot.yaml stands at FT -100 deg, so
#   activate() refused it), and the shipped policies (config/policies) drive FT over the
#   whole simulated range: measured in 5-s episodes, morf_indirect -142..0 deg,
#   morf_d_semi_indirect -132..0, morf_semi_indirect/morf_direct/morf_d_direct -175..0,
#   the reference gaits -106..-57. Commands cannot go beyond the URDF range, so there is no
#   margin to add past it. The published -80..0 deg range probably uses another zero (e.g.
#   the tibia measured from the femur's perpendicular); it MUST be confirmed by calibration
#   on the robot (zero_offset_ticks / direction, and this range) before the first run with
#   torque on: -175 deg folds the tibia against the femur.
# CF EXCEPTION, for the same reason: CF is widened to the simulated -60..130 deg
#   (-1.047198..2.268928 rad). The shipped policies command CF down to -60 deg; with the
#   published -5 deg the bridge would clamp them, the gait on the robot would not be the
#   one learned in simulation, and policy_manager's joint tracking would see every leg
#   "not following". The published -5 deg limiter MUST be checked on the robot too.
# With direction 1 and offset 0 every limit is inside the servo's 0..4095 ticks
# (-175 deg = 57 ticks, -110 deg = 796 ticks, 130 deg = 3527 ticks); the bridge refuses
# limits that are not (so a calibration offset that pushes FT -175 deg out of range is an
# error naming the joint, not a silent clamp).

port: /dev/ttyUSB0
baud_rate: 1000000
servo_model: XM430-W350
# Bus budget at 1 Mbps, return delay 0, 1 ms USB latency, position only: 5.5 ms per cycle
# with the periodic status read (181 Hz); with bus_headroom 0.8 the highest accepted rate
# is 145 Hz. For 150 Hz and more use 3 Mbps (register 8 = 5): 389 Hz, 311 Hz accepted.
control_rate_hz: 100.0
return_delay_us: 0
usb_latency_ms: 1.0
bus_headroom: 0.8
read:
  velocity: false
  current: false
hardware_error_period_cycles: 10
comm:
  retries: 1
  exclude_after_missed_cycles: 3
  probe_period_cycles: 50
watchdog:
  hold_after_ms: 200
  torque_off_after_ms: 2000
startup_speed_rad_s: 0.3
max_speed_rad_s: 1.8
write_position_limits: true
# Servo IDs: leg x 10 + joint (MORF's scheme, 11..63). The leg numbers are a setting.
id_scheme:
  legs: { L1: 1, L2: 2, L3: 3, R1: 4, R2: 5, R3: 6 }
  joints: { tc: 1, cf: 2, ft: 3 }
joints:
  # left front
  - { name: l1_tc, id: 11, direction: 1, zero_offset_ticks: 0, min_rad: -1.919862, max_rad: 0.383972 }
  - { name: l1_cf, id: 12, direction: 1, zero_offset_ticks: 0, min_rad: -1.047198, max_rad: 2.268928 }
  - { name: l1_ft, id: 13, direction: 1, zero_offset_ticks: 0, min_rad: -3.054326, max_rad: 0.0 }
  # left middle
  - { name: l2_tc, id: 21, direction: 1, zero_offset_ticks: 0, min_rad: -0.383972, max_rad: 0.383972 }
  - { name: l2_cf, id: 22, direction: 1, zero_offset_ticks: 0, min_rad: -1.047198, max_rad: 2.268928 }
  - { name: l2_ft, id: 23, direction: 1, zero_offset_ticks: 0, min_rad: -3.054326, max_rad: 0.0 }
  # left hind
  - { name: l3_tc, id: 31, direction: 1, zero_offset_ticks: 0, min_rad: -0.383972, max_rad: 1.919862 }
  - { name: l3_cf, id: 32, direction: 1, zero_offset_ticks: 0, min_rad: -1.047198, max_rad: 2.268928 }
  - { name: l3_ft, id: 33, direction: 1, zero_offset_ticks: 0, min_rad: -3.054326, max_rad: 0.0 }
  # right front
  - { name: r1_tc, id: 41, direction: 1, zero_offset_ticks: 0, min_rad: -0.383972, max_rad: 1.919862 }
  - { name: r1_cf, id: 42, direction: 1, zero_offset_ticks: 0, min_rad: -1.047198, max_rad: 2.268928 }
  - { name: r1_ft, id: 43, direction: 1, zero_offset_ticks: 0, min_rad: -3.054326, max_rad: 0.0 }
  # right middle
  - { name: r2_tc, id: 51, direction: 1, zero_offset_ticks: 0, min_rad: -0.383972, max_rad: 0.383972 }
  - { name: r2_cf, id: 52, direction: 1, zero_offset_ticks: 0, min_rad: -1.047198, max_rad: 2.268928 }
  - { name: r2_ft, id: 53, direction: 1, zero_offset_ticks: 0, min_rad: -3.054326, max_rad: 0.0 }
  # right hind
  - { name: r3_tc, id: 61, direction: 1, zero_offset_ticks: 0, min_rad: -1.919862, max_rad: 0.383972 }
  - { name: r3_cf, id: 62, direction: 1, zero_offset_ticks: 0, min_rad: -1.047198, max_rad: 2.268928 }
  - { name: r3_ft, id: 63, direction: 1, zero_offset_ticks: 0, min_rad: -3.054326, max_rad: 0.0 }
