#!/usr/bin/env bash
# Creates a Python venv with OMPL's Python package (`ompl`, nanobind bindings with libompl in the
# wheel), python-fcl (FCL's binding; its wheel bundles libfcl and libccd) and numpy, for
# benches/peers/ompl_peer.py.
#
#   bash benches/peers/ompl_setup.sh [VENV]        # default /tmp/omplpeer, or $OMPLPEER_VENV
#   $VENV/bin/python benches/peers/ompl_peer.py /tmp/planning_scene.json
#
# The pins are the versions the README's numbers were taken with, verified to install from
# wheels on Python 3.11 (x86_64 Linux). OMPL_VERSION= / FCL_VERSION= / NUMPY_VERSION= (empty)
# take the newest.
set -euo pipefail

VENV="${1:-${OMPLPEER_VENV:-/tmp/omplpeer}}"
PY="${PYTHON:-python3}"
OMPL_VERSION="${OMPL_VERSION-2.0.1}"
FCL_VERSION="${FCL_VERSION-0.7.0.11}"
NUMPY_VERSION="${NUMPY_VERSION-2.4.6}"

pin() { if [ -n "$2" ]; then echo "$1==$2"; else echo "$1"; fi; }

"$PY" --version
if [ ! -x "$VENV/bin/python" ]; then
  "$PY" -m venv "$VENV"
fi
"$VENV/bin/pip" install --quiet --upgrade pip
"$VENV/bin/pip" install --quiet "$(pin ompl "$OMPL_VERSION")" "$(pin python-fcl "$FCL_VERSION")" \
  "$(pin numpy "$NUMPY_VERSION")"
"$VENV/bin/python" - <<'PYEOF'
import importlib.metadata as md
import sys
import fcl, numpy
from ompl import base, geometric  # noqa: F401  (the planners' modules load)
print("python", sys.version.split()[0], "| ompl", md.version("ompl"), "| python-fcl",
      md.version("python-fcl"), "| numpy", numpy.__version__)
PYEOF
