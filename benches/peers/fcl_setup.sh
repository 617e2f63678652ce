#!/usr/bin/env bash
# Creates a Python venv with python-fcl (FCL's Python binding, wheels bundle libfcl) and numpy,
# for benches/peers/fcl_peer.py.
#
#   bash benches/peers/fcl_setup.sh [VENV]        # default /tmp/fclpeer, or $FCLPEER_VENV
#   $VENV/bin/python benches/peers/fcl_peer.py /tmp/collision_scene.json
#
# FCL_VERSION pins the python-fcl version (default: the one the README's numbers were taken
# with; set FCL_VERSION= to take the newest).
set -euo pipefail

VENV="${1:-${FCLPEER_VENV:-/tmp/fclpeer}}"
PY="${PYTHON:-python3}"
FCL_VERSION="${FCL_VERSION-0.7.0.11}"

echo "python-fcl on the index:"
"$PY" -m pip index versions python-fcl 2>/dev/null | head -2 || true

if [ ! -x "$VENV/bin/python" ]; then
  "$PY" -m venv "$VENV"
fi
"$VENV/bin/pip" install --quiet --upgrade pip
if [ -n "$FCL_VERSION" ]; then
  "$VENV/bin/pip" install --quiet "python-fcl==$FCL_VERSION" numpy
else
  "$VENV/bin/pip" install --quiet python-fcl numpy
fi
"$VENV/bin/python" - <<'EOF'
import importlib.metadata as md
import fcl, numpy
print("python-fcl", md.version("python-fcl"), "numpy", numpy.__version__, "module", fcl.__file__)
EOF
