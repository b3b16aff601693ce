# Sourced by the launch scripts: starts node executables in the background and stops them
# all together. The sourcing script sets `me` (its name, for messages), `bin` (the folder of
# the executables) and `extra` (ROS args added to every node), and runs from the repository
# root (for config/<node>.yaml).

pids=()

stop_all() {
    trap - INT TERM
    for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
    wait "${pids[@]}" 2>/dev/null || true
}
trap 'stop_all; exit 130' INT
trap 'stop_all; exit 143' TERM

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
