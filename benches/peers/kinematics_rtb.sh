#!/usr/bin/env bash
# The Robotics Toolbox for Python's kinematics timings, for the README's table
# beside gpcal's (`cargo bench -p gpcal-benches --bench kinematics`). Installs
# into the local venv benches/peers/.venv; nothing here is needed by the tests.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
venv="$here/.venv"
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/pip" install -q roboticstoolbox-python
"$venv/bin/python" "$here/kinematics_rtb.py"
