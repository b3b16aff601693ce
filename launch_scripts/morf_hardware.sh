#!/usr/bin/env bash
# Starts the node suite on the REAL MORF: hardware_bridge (18 Dynamixel servos on one
# Protocol 2.0 bus) + cpg_rbf_controller + policy_manager, each with its config/ params
# file. The simulated suite is launch_scripts/sim.sh: only the bridge differs (same topics
# and services), so the controller and the policy manager run unchanged.
#
#   launch_scripts/morf_hardware.sh [PORT] [--record DIR] [-- extra ROS args for every node]
#     PORT   serial port of the USB adapter (default: hardware.yaml's, /dev/ttyUSB0)
#     --record DIR   also run bag_recorder (started first): a rosbag2 folder DIR (must not
#            exist) of config/bag_recorder.yaml's topics, closed when the suite stops
#   e.g.  launch_scripts/morf_hardware.sh /dev/ttyUSB1
#         launch_scripts/morf_hardware.sh /dev/ttyUSB0 --record out/robot_bag
#
# Before the first run read robots/morf/hardware.yaml (IDs, baud, latency timer and the
# CALIBRATION of every servo; FT limits must be confirmed on the robot). hardware_bridge
# stands MORF up slowly to its initial pose, holds it until the controller's first
# command, holds then turns torque off when commands stop (watchdog), and turns torque off
# on Ctrl-C / SIGTERM. E-stop at any time:
#   ros2 service call /hardware_bridge/estop std_srvs/srv/Trigger
# Try it on the servo-bus emulator first:  servo_bus_emulator   (prints a pty path)
#   launch_scripts/morf_hardware.sh /dev/pts/N
#
# Binaries come from $CPG_RBF_BIN_DIR (default target/release; build them with
# `cargo build --release --bins`). The bridge is required; a missing
# controller or policy manager is reported and skipped. When one node exits, the others
# are stopped too (the bridge turns torque off).
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
caller_dir="$PWD"
cd "$repo"

me=morf_hardware.sh
# shellcheck source=lib/suite.sh
source "$repo/launch_scripts/lib/suite.sh"
parse_suite_args "[PORT] [--record DIR] [-- ROS args]" "$@"
port="${positional[0]:-}"
if [[ ${#positional[@]} -gt 1 ]]; then
    echo "morf_hardware.sh: usage: morf_hardware.sh [PORT] [--record DIR] [-- ROS args]" >&2
    exit 2
fi
if [[ -n "$port" && ! -e "$port" ]]; then
    echo "morf_hardware.sh: no serial port $port" >&2
    exit 2
fi

bin="${CPG_RBF_BIN_DIR:-$repo/target/release}"
require_bin hardware_bridge

start_recorder_if_asked
bridge_args=(-p robot:=morf)
[[ -n "$port" ]] && bridge_args+=(-p "port:=$port")
start hardware_bridge "${bridge_args[@]}"
start cpg_rbf_controller -p robot:=morf -p use_sim_time:=false
start policy_manager -p robot:=morf -p use_sim_time:=false

wait_any_then_stop_all
