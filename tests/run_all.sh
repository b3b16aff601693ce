#!/usr/bin/env bash
# Runs every test of the suite: sets up the Python peers the tests talk to (Cyclone DDS,
# the ROBOTIS SDK, the rosbags bag reader, MuJoCo as the second engine) in <repo>/.venv,
# then `cargo test --workspace`.
#
# Needs: the Rust toolchain, python3 with venv/pip, and the Debian package python3-rosidl
# (the real ROS 2 IDL parser, used with /usr/bin/python3). `tests/run_all.sh --with-apt`
# installs the Debian package too (root). Extra arguments go to cargo test.
set -euo pipefail

repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$repo"

apt=""
if [[ "${1:-}" == "--with-apt" ]]; then
    apt="--with-apt"
    shift
fi

bash tests/python/setup.sh $apt
venv="${CPG_RBF_VENV:-$repo/.venv}"
if ! "$venv/bin/python" -c 'import dynamixel_sdk' 2>/dev/null; then
    echo "run_all.sh: installing tests/python/dynamixel_requirements.txt into $venv"
    "$venv/bin/python" -m pip install --quiet -r tests/python/dynamixel_requirements.txt
fi
if ! "$venv/bin/python" -c 'import rosbags' 2>/dev/null; then
    echo "run_all.sh: installing tests/python/bag_requirements.txt into $venv"
    "$venv/bin/python" -m pip install --quiet -r tests/python/bag_requirements.txt
fi
if ! "$venv/bin/python" -c 'import mujoco, numpy' 2>/dev/null; then
    echo "run_all.sh: installing tests/python/sim_requirements.txt into $venv"
    "$venv/bin/python" -m pip install --quiet -r tests/python/sim_requirements.txt
fi
export CPG_RBF_VENV="$venv"
export PYTHON="$venv/bin/python"
# The second engine of the sim-to-sim tests (legged_sim::mujoco).
export CPG_RBF_SIM_PYTHON="$venv/bin/python"

cargo test --workspace --no-fail-fast "$@"
