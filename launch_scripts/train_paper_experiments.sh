#!/usr/bin/env bash
# Trains every experiment of the paper (VI-B-1 and VI-B-2: 17 experiments x 5 repeats x
# 350 PI^BB iterations), then exports the best policy of each to config/policies/ and draws
# the figures into out/figures/. Resumable: run it again after an interruption and it
# continues where it stopped (finished runs are not redone, a partial run resumes from its
# checkpoint).
#
#   launch_scripts/train_paper_experiments.sh [extra cpg-rbf train arguments, e.g. --iterations 100]
#   launch_scripts/train_paper_experiments.sh --pool [--concurrent N] [--iterations N] [-- ROS args]
#
# In-process (the default): one experiment after the other with `cpg-rbf train`, in this
# order: MORF first (its converged semi-indirect policy is MORF-D's prior knowledge), then
# MORF-D, the prior-knowledge run, Laikago and Alpha.
#
# --pool: the same runs on a pool of episode workers (launch_scripts/episode_workers.sh on
# any host of the same ROS_DOMAIN_ID), each experiment by its own trainer
# (launch_scripts/train_pool.sh: pibb_trainer, its 5 repeats one after the other), N
# experiments at once (--concurrent N, 1..17, default 2), started in the order above as
# slots free. morf_d_semi_indirect_prior starts only once morf_semi_indirect has finished
# and its policy is exported (it is the prior's initial policy). The trainers share the
# workers fairly: a worker runs at most its capacity of episodes at once, and the requests
# waiting for it are served by trainer in turn (one of each trainer with work waiting,
# then again), so N trainers on one pool each get about 1/N of it while all of them wait
# and none starves. Every run is bit-identical to its in-process run and resumes like it
# (the same runs/ folder: kill the script and rerun it). With several runs at once an
# episode may wait at a shared worker for up to about N episodes before it starts, which
# the trainer's `episode_timeout_s` (default 60 s) counts: keep it above N times the
# longest episode. Logs: $LOG_DIR (default $RUNS_DIR/logs), one file per experiment.
#   --concurrent N   experiments trained at once (1..17; default 2)
#   --iterations N   override every experiment's iterations (1..100000)
#   -- ROS args      passed to every trainer, e.g. -- -p episode_timeout_s:=120.0
#   environment: RUNS_DIR (runs), LOG_DIR, ROS_DOMAIN_ID, CPG_RBF_DDS_INTERFACES,
#     CPG_RBF_DDS_PEERS (as for train_pool.sh); CPG_RBF_BIN_DIR: take cpg-rbf and
#     pibb_trainer from there instead of building them (cargo build --release).
#   e.g.  launch_scripts/episode_workers.sh &        # here and/or on other hosts
#         launch_scripts/train_paper_experiments.sh --pool --concurrent 4
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
me=train_paper_experiments.sh
exp=config/experiments

pool=false
for a in "$@"; do
    [[ $a == -- ]] && break
    [[ $a == --pool ]] && pool=true
done

if [[ $pool == false ]]; then
    if [[ -n ${CPG_RBF_BIN_DIR:-} ]]; then
        cpg="$CPG_RBF_BIN_DIR/cpg-rbf"
    else
        cargo build --release --bin cpg-rbf
        cpg=target/release/cpg-rbf
    fi
    for robot in morf morf_d laikago alpha; do
        for variant in indirect semi_indirect direct cpg_only; do
            "$cpg" train "$exp/${robot}_${variant}.yaml" --plain "$@"
        done
        if [[ $robot == morf ]]; then
            "$cpg" export-policies --experiment morf_semi_indirect
        fi
        if [[ $robot == morf_d ]]; then
            "$cpg" train "$exp/morf_d_semi_indirect_prior.yaml" --plain "$@"
        fi
    done
    "$cpg" export-policies
    "$cpg" figures
    exit 0
fi

usage="usage: $me --pool [--concurrent N] [--iterations N] [-- ROS args]"
concurrent=2
trainer_args=()
while [[ $# -gt 0 ]]; do
    case "$1" in
    --pool) shift ;;
    --concurrent)
        [[ $# -ge 2 ]] || { echo "$me: --concurrent needs a count: $usage" >&2; exit 2; }
        concurrent="$2"
        shift 2
        ;;
    --iterations)
        [[ $# -ge 2 ]] || { echo "$me: --iterations needs a count: $usage" >&2; exit 2; }
        if ! [[ $2 =~ ^[1-9][0-9]*$ ]] || [[ $2 -gt 100000 ]]; then
            echo "$me: --iterations must be 1..100000, not '$2'" >&2
            exit 2
        fi
        trainer_args+=(-p "iterations:=$2")
        shift 2
        ;;
    --)
        shift
        trainer_args+=("$@")
        break
        ;;
    *)
        echo "$me: '$1' is not an option of --pool: $usage" >&2
        exit 2
        ;;
    esac
done
if ! [[ $concurrent =~ ^[1-9][0-9]*$ ]] || [[ $concurrent -gt 17 ]]; then
    echo "$me: --concurrent must be 1..17, not '$concurrent'" >&2
    exit 2
fi

if [[ -n ${CPG_RBF_BIN_DIR:-} ]]; then
    cpg="$CPG_RBF_BIN_DIR/cpg-rbf"
else
    cargo build --release --bin cpg-rbf --bin pibb_trainer
    cpg=target/release/cpg-rbf
    export CPG_RBF_BIN_DIR="$PWD/target/release"
fi
runs="${RUNS_DIR:-runs}"
logs="${LOG_DIR:-$runs/logs}"
mkdir -p "$logs"
export RUNS_DIR="$runs"

# The in-process order; the prior waits for morf_semi_indirect's export.
pending=()
for robot in morf morf_d laikago alpha; do
    for variant in indirect semi_indirect direct cpg_only; do
        pending+=("${robot}_${variant}")
    done
    [[ $robot == morf_d ]] && pending+=(morf_d_semi_indirect_prior)
done
prior_ready=false
declare -A running=() started_at=()
failed=()

# shellcheck source=lib/suite.sh
source launch_scripts/lib/suite.sh
stop_running() { stop_pids "${!running[@]}"; }
trap 'stop_running; exit 130' INT
trap 'stop_running; exit 143' TERM

echo "$me: ${#pending[@]} experiments on the pool, $concurrent at once; logs in $logs" >&2
while [[ ${#pending[@]} -gt 0 || ${#running[@]} -gt 0 ]]; do
    # Start what may start, in order, while slots are free (none after a failure).
    rest=()
    for e in "${pending[@]}"; do
        if [[ ${#running[@]} -lt $concurrent && ${#failed[@]} -eq 0 ]] &&
            [[ $e != morf_d_semi_indirect_prior || $prior_ready == true ]]; then
            launch_scripts/train_pool.sh "$exp/$e.yaml" -- "${trainer_args[@]}" >"$logs/$e.log" 2>&1 &
            running[$!]=$e
            started_at[$e]=$SECONDS
            echo "$me: started $e (${#running[@]} running)" >&2
        else
            rest+=("$e")
        fi
    done
    pending=("${rest[@]}")
    if [[ ${#running[@]} -eq 0 ]]; then
        break
    fi
    status=0
    wait -n -p done_pid "${!running[@]}" || status=$?
    e="${running[$done_pid]}"
    unset "running[$done_pid]"
    if [[ $status -ne 0 ]]; then
        echo "$me: $e failed (status $status, see $logs/$e.log); no new experiment starts" >&2
        failed+=("$e")
        continue
    fi
    echo "$me: finished $e in $((SECONDS - started_at[$e])) s" >&2
    if [[ $e == morf_semi_indirect ]]; then
        "$cpg" export-policies --runs "$runs" --experiment morf_semi_indirect
        prior_ready=true
    fi
done
if [[ ${#failed[@]} -gt 0 ]]; then
    echo "$me: failed: ${failed[*]}; rerun to resume (finished runs are not redone)" >&2
    exit 1
fi
"$cpg" export-policies --runs "$runs"
"$cpg" figures --runs "$runs"
