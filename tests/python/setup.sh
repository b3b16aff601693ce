#!/usr/bin/env bash
# Idempotent set-up of the Python side of the real-peer tests.
#
# Creates a virtual environment (default /work/main/.venv relative to the repository:
# <repo>/.venv; override with CPG_RBF_VENV=/some/path) and installs Eclipse Cyclone DDS
# from PyPI (`cyclonedds`, whose wheel bundles the C library) into it. The Rust tests in
# nodes/ros/ros_glue/tests/ find the interpreter at $CPG_RBF_VENV/bin/python (or
# <repo>/.venv/bin/python) and FAIL when it is missing or cannot import cyclonedds.
#
# The ROS 2 IDL parser test (msgs/tests/) needs the Debian packages instead, run with the
# system /usr/bin/python3:  apt-get install -y python3-rosidl
# Pass --with-apt to have this script install them too (needs root).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
venv="${CPG_RBF_VENV:-$repo/.venv}"
python="${PYTHON:-python3}"
cyclonedds_version="${CYCLONEDDS_VERSION:-11.0.1}"

if [[ "${1:-}" == "--with-apt" ]]; then
    if ! /usr/bin/python3 -c 'import rosidl_adapter.parser' 2>/dev/null; then
        export DEBIAN_FRONTEND=noninteractive
        apt-get update -qq
        apt-get install -y -qq python3-rosidl >/dev/null
    fi
fi

if [[ ! -x "$venv/bin/python" ]]; then
    echo "setup.sh: creating venv $venv with $($python --version 2>&1)"
    "$python" -m venv "$venv"
fi

if ! "$venv/bin/python" -c "import sys, importlib.metadata as m; sys.exit(0 if m.version('cyclonedds') == '$cyclonedds_version' else 1)" 2>/dev/null; then
    echo "setup.sh: installing cyclonedds==$cyclonedds_version into $venv"
    "$venv/bin/python" -m pip install --quiet "cyclonedds==$cyclonedds_version"
fi

"$venv/bin/python" - <<'PY'
import importlib.metadata as m
from cyclonedds.domain import DomainParticipant  # noqa: F401  (loads the bundled C library)
print(f"setup.sh: cyclonedds {m.version('cyclonedds')} ready")
PY
