#!/usr/bin/env bash
# Starts the node suite on the SIMULATED robot: sim_bridge + cpg_rbf_controller +
# policy_manager, each with its config/ params file. The same suite on the real robot is
# launch_scripts/morf_hardware.sh: only the bridge differs (same topics and services).
#
#   launch_scripts/sim.sh [ROBOT] [paced|lockstep] [--record DIR] [-- extra ROS args for every node]
#     ROBOT    robot folder under robots/ (default morf)
#     mode     paced (default: real time, 60 Hz on wall time) or lockstep (as fast as the
#              controller answers; the controller ticks on /clock)
#     --record DIR   also run bag_recorder (started first): a rosbag2 folder DIR (must not
#              exist) of config/bag_recorder.yaml's topics, closed when the suite stops
#   e.g.  launch_scripts/sim.sh morf lockstep -- --log-level warn
#         launch_scripts/sim.sh --record out/walk_bag
#         POLICY=alpha_semi_indirect launch_scripts/sim.sh alpha
#
# MORF runs config/policy_manager.yaml's fault map (morf_indirect; R2 broken: the MORF-D
# policy). Any other robot runs the policy $POLICY (default <robot>_indirect, a file in
# config/policies/) with no leg-fault policies.
#
# sim_bridge is the clock: it publishes /clock in both modes, and the controller and the
# policy manager run with use_sim_time:=true. Binaries come from $CPG_RBF_BIN_DIR (default
# target/release; build them with `cargo build --release --bins`). The
# bridge is required; a missing controller or policy manager is reported and skipped.
# Ctrl-C (or SIGTERM) stops every node; when one node exits, the others are stopped too.
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
caller_dir="$PWD"
cd "$repo"

me=sim.sh
# shellcheck source=lib/suite.sh
source "$repo/launch_scripts/lib/suite.sh"
parse_suite_args "[ROBOT] [paced|lockstep] [--record DIR] [-- ROS args]" "$@"
robot="${positional[0]:-morf}"
mode="${positional[1]:-paced}"
if [[ ${#positional[@]} -gt 2 ]]; then
    echo "sim.sh: usage: sim.sh [ROBOT] [paced|lockstep] [--record DIR] [-- ROS args]" >&2
    exit 2
fi
case "$mode" in
    paced | lockstep) ;;
    *) echo "sim.sh: mode must be paced or lockstep, not '$mode'" >&2; exit 2 ;;
esac
if [[ ! -f "robots/$robot/robot.yaml" ]]; then
    echo "sim.sh: no robot folder robots/$robot (robots: $(ls robots | tr '\n' ' '))" >&2
    exit 2
fi

manager_args=(-p "robot:=$robot" -p use_sim_time:=true)
if [[ $robot != morf ]]; then
    policy="${POLICY:-${robot}_indirect}"
    if [[ ! -f "config/policies/$policy.yaml" ]]; then
        echo "sim.sh: no policy config/policies/$policy.yaml (set POLICY to one of: $(cd config/policies && ls "$robot"_*.yaml 2>/dev/null | sed 's/\.yaml$//' | tr '\n' ' '))" >&2
        exit 2
    fi
    manager_args+=(-p "fault_policies:=[\"none=$policy\"]")
fi

bin="${CPG_RBF_BIN_DIR:-$repo/target/release}"
require_bin sim_bridge

start_recorder_if_asked
start sim_bridge -p "robot:=$robot" -p "mode:=$mode"
start cpg_rbf_controller -p "robot:=$robot" -p use_sim_time:=true
start policy_manager "${manager_args[@]}"

wait_any_then_stop_all
