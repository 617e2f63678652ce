#!/usr/bin/env bash
# Creates a Python venv with python-fcl (FCL's Python binding; its wheels bundle libfcl and
# libccd) and numpy, for benches/peers/fcl_peer.py.
#
#   bash benches/peers/fcl_setup.sh [VENV]            # default /tmp/fclpeer, or $FCLPEER_VENV
#   FCL_CXX=1 bash benches/peers/fcl_setup.sh         # also FCL's C++ headers (apt libfcl-dev), for --cxx
#   $VENV/bin/python benches/peers/fcl_peer.py /tmp/collision_scene.json --cxx
#
# FCL_VERSION pins python-fcl (default: the version the README's numbers were taken with; set
# FCL_VERSION= for the newest on the index).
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
"$VENV/bin/python" - <<'PYEOF'
import importlib.metadata as md
import fcl, numpy
print("python-fcl", md.version("python-fcl"), "numpy", numpy.__version__, "module", fcl.__file__)
PYEOF

if [ "${FCL_CXX:-0}" = "1" ]; then
  # headers of the same FCL version (0.7.0) as the wheel's libfcl, plus Eigen and libccd headers
  if ! dpkg -s libfcl-dev >/dev/null 2>&1; then
    SUDO=""
    [ "$(id -u)" -ne 0 ] && SUDO="sudo"
    $SUDO apt-get update -qq
    $SUDO apt-get install -y -qq --no-install-recommends libfcl-dev g++
  fi
  dpkg-query -W -f='libfcl-dev ${Version}\n' libfcl-dev
fi
