#!/usr/bin/env bash
# The main job: the paper's online damage compensation (experiment VI-B-3, Fig. 9) over
# ROS 2 in simulation, end to end, recorded and reported. Builds the node executables
# (release; the first build takes a while), then runs cpg_rbf_demo:
#   bag_recorder + sim_bridge (MORF, real time) + cpg_rbf_controller + policy_manager;
#   MORF walks on six legs; R2 breaks in the simulation only; policy_manager finds it from
#   joint tracking and swaps to the MORF-D policy; MORF walks on; R2 is repaired and the
#   fault cleared; it swaps back and walks on; every node is stopped; the report is made
#   from the bag.
#
#   launch_scripts/demo.sh [cpg_rbf_demo options]
#     --walk-s S         sim seconds of each of the three walks (default 30: ~2 minutes)
#     --out DIR          output folder (default out/demo/<date-time>): bag/, logs/, report/
#     --mode lockstep    as fast as possible instead of real time
#     --report-only BAG  only remake the report of an existing bag
#   e.g.  launch_scripts/demo.sh --walk-s 10 --out out/short_demo
#
# Exit status 0 when every check of the report holds and every node stopped cleanly.
# Binaries come from $CPG_RBF_BIN_DIR when set (not built then), else target/release.
# Ctrl-C stops every node (the bag is closed) and exits 130.
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

if [[ -n ${CPG_RBF_BIN_DIR:-} ]]; then
    bin="$CPG_RBF_BIN_DIR"
else
    echo "demo.sh: building the nodes (cargo build --release --bins)" >&2
    (cd "$repo" && cargo build --release --bins)
    bin="$repo/target/release"
fi
if [[ ! -x "$bin/cpg_rbf_demo" ]]; then
    echo "demo.sh: $bin/cpg_rbf_demo not found: cargo build --release --bins" >&2
    exit 1
fi
exec "$bin/cpg_rbf_demo" --bin-dir "$bin" --repo "$repo" "$@"
