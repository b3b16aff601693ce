# Sourced by the launch scripts: starts node executables in the background and stops them
# all together. The sourcing script sets `me` (its name, for messages), `bin` (the folder of
# the executables) and `extra` (ROS args added to every node; `parse_suite_args` sets it),
# and runs from the repository root (for config/<node>.yaml).

pids=()

# stop_pids PID...: SIGTERM to each, then waits for all of them (traps cleared first, so a
# second Ctrl-C does not interrupt the wait).
stop_pids() {
    trap - INT TERM
    for p in "$@"; do kill -TERM "$p" 2>/dev/null || true; done
    wait "$@" 2>/dev/null || true
}

stop_all() { stop_pids "${pids[@]}"; }
trap 'stop_all; exit 130' INT
trap 'stop_all; exit 143' TERM

# require_bin NAME: exits 1, saying how to build it, unless `$bin/NAME` is an executable.
require_bin() {
    if [[ ! -x "$bin/$1" ]]; then
        echo "$me: $bin/$1 not found: cargo build --release --bins" >&2
        exit 1
    fi
}

# start NAME ARGS...: the executable with its params file (if the repository has one).
start() {
    local name="$1"
    shift
    if [[ ! -x "$bin/$name" ]]; then
        echo "$me: $bin/$name not found, not started" >&2
        return 0
    fi
    local params=()
    [[ -f "config/$name.yaml" ]] && params=(--params-file "config/$name.yaml")
    echo "$me: $name --ros-args ${params[*]} $* ${extra[*]}" >&2
    "$bin/$name" --ros-args "${params[@]}" "$@" "${extra[@]}" &
    pids+=("$!")
}

# Waits until one node ends, then stops the others; returns that node's exit status (a
# node that failed to start, e.g. on a bad parameter, makes the script fail).
wait_any_then_stop_all() {
    local status=0
    wait -n "${pids[@]}" || status=$?
    if [[ $status -ne 0 ]]; then
        echo "$me: a node exited with status $status; stopping the others" >&2
    fi
    stop_all
    return "$status"
}

# parse_suite_args USAGE ARGS...: a suite script's command line `[OWN ARGS] [--record DIR]
# [-- ROS args]` split into `positional` (the script's own arguments), `record` (the folder
# after --record, or empty) and `extra` (everything after --). USAGE is the script's
# arguments for the message when --record has no folder (exit 2).
parse_suite_args() {
    local usage="$1"
    shift
    positional=()
    record=""
    while [[ $# -gt 0 && $1 != -- ]]; do
        if [[ $1 == --record ]]; then
            if [[ $# -lt 2 || -z $2 || $2 == -- ]]; then
                echo "$me: --record needs a folder: $me $usage" >&2
                exit 2
            fi
            record="$2"
            shift 2
            continue
        fi
        positional+=("$1")
        shift
    done
    [[ $# -gt 0 ]] && shift
    extra=("$@")
}

# start_recorder_if_asked: with --record DIR, bag_recorder (started before the other
# nodes) writing the rosbag2 folder DIR, relative to `caller_dir` (the caller's folder, not
# the repository's). A folder that exists and is not empty is refused (exit 2): a recording
# never overwrites.
start_recorder_if_asked() {
    [[ -n $record ]] || return 0
    [[ $record == /* ]] || record="$caller_dir/$record"
    require_bin bag_recorder
    if [[ -e $record ]] && [[ -n $(ls -A "$record") ]]; then
        echo "$me: --record $record exists and is not empty (a recording never overwrites)" >&2
        exit 2
    fi
    start bag_recorder -p "output:=$record"
}
