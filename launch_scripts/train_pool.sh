#!/usr/bin/env bash
# Trains one experiment on the pool of episode workers (launch_scripts/episode_workers.sh,
# on this host or others on the same ROS_DOMAIN_ID): pibb_trainer with backend dds. The
# run is bit-identical to `cpg_rbf train` in-process and resumes like it (same runs/ folder).
#
#   launch_scripts/train_pool.sh EXPERIMENT [-- extra ROS args for the trainer]
#     EXPERIMENT  an experiment file (e.g. config/experiments/morf_indirect.yaml)
#   environment:
#     RUNS_DIR   where runs go (default runs)
#     ROS_DOMAIN_ID, CPG_RBF_DDS_INTERFACES, CPG_RBF_DDS_PEERS   as for the workers
#   e.g.  launch_scripts/train_pool.sh config/experiments/morf_indirect.yaml
#         launch_scripts/train_pool.sh config/experiments/morf_indirect.yaml -- \
#             -p worker_heartbeat_timeout_s:=2.0 -p worker_wait_s:=600.0
#
# Pool settings (pibb_trainer parameters): worker_heartbeat_timeout_s (1.0),
# episode_timeout_s (60), max_rejections (3), worker_wait_s (0 = wait for workers forever),
# worker_status_topic (/episode_workers). With no worker alive the trainer waits and logs
# "waiting for episode workers" every 5 s. Binaries come from $CPG_RBF_BIN_DIR (default
# target/release).
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
caller_dir="$PWD"
cd "$repo"

if [[ $# -lt 1 || $1 == -- ]]; then
    echo "train_pool.sh: usage: train_pool.sh EXPERIMENT [-- ROS args]" >&2
    exit 2
fi
experiment="$1"
shift
if [[ $# -gt 0 ]]; then
    if [[ $1 != -- ]]; then
        echo "train_pool.sh: usage: train_pool.sh EXPERIMENT [-- ROS args]" >&2
        exit 2
    fi
    shift
fi
extra=("$@")
# Relative paths are the caller's.
if [[ $experiment != /* && -f $caller_dir/$experiment ]]; then
    experiment="$caller_dir/$experiment"
fi
if [[ ! -f $experiment ]]; then
    echo "train_pool.sh: no experiment file $experiment" >&2
    exit 2
fi
runs="${RUNS_DIR:-runs}"
[[ $runs == /* ]] || runs="$caller_dir/$runs"

bin="${CPG_RBF_BIN_DIR:-$repo/target/release}"
me=train_pool.sh
# shellcheck source=lib/suite.sh
source "$repo/launch_scripts/lib/suite.sh"
require_bin pibb_trainer

start pibb_trainer -p backend:=dds -p "experiment:=$experiment" -p "runs_dir:=$runs"
wait_any_then_stop_all
