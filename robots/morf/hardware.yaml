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
#   * CALIBRATE direction and zero_offset_ticks per servo with the robot hung up:
#     dxl_bridge_check calibrate robots/morf/hardware.yaml (guided: reference pose below,
#     a 0.1-rad check of each joint's direction; README of dynamixel_bridge, with the first
#     power-on checklist). It writes calibration.yaml and sets the calibration: line below.
#     The values in joints (direction 1, offset 0) are placeholders for an uncalibrated
#     robot, used only while no calibration file is named.
#
# Joint limits: NOT here. A joint's range is declared once, in the robot's URDF
#   (robots/morf/morf.urdf <limit>s, MORF's real joint limiter: TC front -110..22 deg
#   mirrored, middle -22..22 deg, CF -5..130 deg, FT -170..-90 deg in the URDF's straight-leg
#   convention = the authors' -80..0 deg from the tibia perpendicular to the femur; the
#   URDF's header says why). The bridge takes every joint's limits from there, clamps every
#   command to them, writes them to the servos' Min/Max Position Limit and checks that each
#   limit maps to a servo position inside 0..4095 ticks with the calibration below (an offset
#   that pushes a limit out of range is an error naming the joint). A joint entry may give
#   min_rad / max_rad only to TIGHTEN the robot's range; a value that widens it is refused.
# With direction 1 and offset 0 every limit is inside the servo's range (FT -170 deg = 114
#   ticks, TC -110 deg = 796 ticks, CF 130 deg = 3527 ticks). The zero convention (FT 0 =
#   straight leg) MUST be confirmed by calibration on the robot before the first run with
#   torque on.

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
# A servo that does not answer costs at most one reply timeout (its wire time + return
# delay + USB latency + reply_timeout_us, ~4.2 ms here) per cycle, and is excluded (leg
# fault "lost") after exclude_after_missed_cycles cycles in a row; a cycle in which no servo
# answers at all is a bus fault and excludes nothing. One excluded servo is pinged every
# probe_period_cycles, in the room the cycle leaves in its period.
comm:
  retries: 1
  reply_timeout_us: 3000
  exclude_after_missed_cycles: 5
  probe_period_cycles: 50
watchdog:
  hold_after_ms: 200
  torque_off_after_ms: 2000
startup_speed_rad_s: 0.3
max_speed_rad_s: 1.8
write_position_limits: true
# Guided calibration (dxl_bridge_check calibrate, README of dynamixel_bridge): the pose
# the legs are put in by hand, per joint role (rad): TC 0 (leg at right angles to the body's
# long axis), CF 0 (femur level with the body), FT -90 deg (tibia at right angles to the
# femur, pointing down). The tool writes calibration.yaml beside this file and uncomments
# the line below; its directions and offsets then replace those in joints.
reference_pose_rad: { tc: 0.0, cf: 0.0, ft: -1.57079633 }
# calibration: calibration.yaml
# Servo IDs: leg x 10 + joint (MORF's scheme, 11..63). The leg numbers are a setting.
id_scheme:
  legs: { L1: 1, L2: 2, L3: 3, R1: 4, R2: 5, R3: 6 }
  joints: { tc: 1, cf: 2, ft: 3 }
joints:
  # left front
  - { name: l1_tc, id: 11, direction: 1, zero_offset_ticks: 0 }
  - { name: l1_cf, id: 12, direction: 1, zero_offset_ticks: 0 }
  - { name: l1_ft, id: 13, direction: 1, zero_offset_ticks: 0 }
  # left middle
  - { name: l2_tc, id: 21, direction: 1, zero_offset_ticks: 0 }
  - { name: l2_cf, id: 22, direction: 1, zero_offset_ticks: 0 }
  - { name: l2_ft, id: 23, direction: 1, zero_offset_ticks: 0 }
  # left hind
  - { name: l3_tc, id: 31, direction: 1, zero_offset_ticks: 0 }
  - { name: l3_cf, id: 32, direction: 1, zero_offset_ticks: 0 }
  - { name: l3_ft, id: 33, direction: 1, zero_offset_ticks: 0 }
  # right front
  - { name: r1_tc, id: 41, direction: 1, zero_offset_ticks: 0 }
  - { name: r1_cf, id: 42, direction: 1, zero_offset_ticks: 0 }
  - { name: r1_ft, id: 43, direction: 1, zero_offset_ticks: 0 }
  # right middle
  - { name: r2_tc, id: 51, direction: 1, zero_offset_ticks: 0 }
  - { name: r2_cf, id: 52, direction: 1, zero_offset_ticks: 0 }
  - { name: r2_ft, id: 53, direction: 1, zero_offset_ticks: 0 }
  # right hind
  - { name: r3_tc, id: 61, direction: 1, zero_offset_ticks: 0 }
  - { name: r3_cf, id: 62, direction: 1, zero_offset_ticks: 0 }
  - { name: r3_ft, id: 63, direction: 1, zero_offset_ticks: 0 }
