#!/usr/bin/env bash
# Starts episode workers on this host for a trainer's pool (pibb_trainer with backend dds):
# each runs PI^BB rollouts only (no live simulation, no /clock) and announces itself on
# /episode_workers; a trainer on the same ROS_DOMAIN_ID uses it from its next free slot.
#
#   launch_scripts/episode_workers.sh [COUNT] [-- extra ROS args for every worker]
#     COUNT     workers to start (default 1: one worker runs CAPACITY episodes at once,
#               so one per host is the usual choice)
#   environment:
#     CAPACITY  episodes at once per worker (default 0 = every core; capped at the cores)
#     ROS_DOMAIN_ID  the trainer's domain
#     CPG_RBF_DDS_INTERFACES  IP addresses DDS uses (default loopback only: set it, e.g. to
#               this host's address or "all", for a trainer on another host)
#     CPG_RBF_DDS_PEERS  unicast discovery peers, e.g. the trainer's host (comma separated
#               IPv4 addresses or host names; given, DDS uses no multicast): for networks
#               multicast does not cross
#   e.g.  CPG_RBF_DDS_INTERFACES=all launch_scripts/episode_workers.sh
#         CPG_RBF_DDS_INTERFACES=10.0.0.2 CPG_RBF_DDS_PEERS=10.0.0.1 launch_scripts/episode_workers.sh
#         CAPACITY=1 launch_scripts/episode_workers.sh 2 -- --log-level warn
#
# Workers are named worker_<host>_<k> (unique in the pool as long as host names are).
# Binaries come from $CPG_RBF_BIN_DIR (default target/release; build them with
# `cargo build --release --bins`). Ctrl-C (or SIGTERM) stops every worker;
# when one exits, the others are stopped too.
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$repo"

count=1
if [[ $# -gt 0 && $1 != -- ]]; then
    count="$1"
    shift
fi
if ! [[ $count =~ ^[1-9][0-9]*$ ]] || [[ $count -gt 64 ]]; then
    echo "episode_workers.sh: COUNT must be 1..64, not '$count': episode_workers.sh [COUNT] [-- ROS args]" >&2
    exit 2
fi
if [[ $# -gt 0 ]]; then
    if [[ $1 != -- ]]; then
        echo "episode_workers.sh: usage: episode_workers.sh [COUNT] [-- ROS args]" >&2
        exit 2
    fi
    shift
fi
extra=("$@")
capacity="${CAPACITY:-0}"
if ! [[ $capacity =~ ^[0-9]+$ ]]; then
    echo "episode_workers.sh: CAPACITY must be a count (0 = every core), not '$capacity'" >&2
    exit 2
fi

bin="${CPG_RBF_BIN_DIR:-$repo/target/release}"
me=episode_workers.sh
# shellcheck source=lib/suite.sh
source "$repo/launch_scripts/lib/suite.sh"
require_bin episode_worker

host="$(hostname 2>/dev/null || cat /proc/sys/kernel/hostname)"
host="$(echo "$host" | tr -c 'a-zA-Z0-9_\n' '_' | tr 'A-Z' 'a-z')"
[[ $host =~ ^[a-z_] ]] || host="h$host"

for k in $(seq 1 "$count"); do
    start episode_worker -r "__node:=worker_${host}_$k" -p "capacity:=$capacity"
done
wait_any_then_stop_all
