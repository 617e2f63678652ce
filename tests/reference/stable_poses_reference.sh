#!/usr/bin/env bash
# Reference stable poses of the three part meshes, for tests/stable_poses.rs.
#
# Runs ../shared/bench/stable/stable_poses_ref.py (trimesh.poses.compute_stable_poses, the facet
# check and a pybullet drop test) on each part and gathers the results, the exact command
# lines and the package versions into tests/data/stable_poses_reference.json. The Rust tests
# only read that JSON; they never run Python.
#
# Run from the project root:  bash tests/reference/stable_poses_reference.sh
# (DROPS=N overrides the 1000 drops per part; 1000 gives a binomial standard error of
# at most 1.6 percentage points, so 5-point differences are real, not sampling noise)
# Needs a venv at $VENV (default /tmp/stableref) with:
#   python3 -m venv /tmp/stableref
#   /tmp/stableref/bin/pip install trimesh numpy scipy networkx shapely rtree pybullet
set -euo pipefail
VENV=${VENV:-/tmp/stableref}
PY="$VENV/bin/python"
REF=../shared/bench/stable/stable_poses_ref.py
DROPS=${DROPS:-1000}
OUT=tests/data/stable_poses_reference.json
TMP=$(mktemp -d)
PARTS=("data/parts/ring_terminal_m5_6mm2.stl 0.001" "data/parts/featuretype.STL 0.0254" "data/parts/idler_riser.STL 0.0254")
i=0
for spec in "${PARTS[@]}"; do
  set -- $spec
  cmd="$PY $REF $1 --scale $2 --drops $DROPS --seed 0 --json $TMP/$i.json"
  echo "$cmd" > "$TMP/$i.cmd"
  $cmd > "$TMP/$i.txt"
  i=$((i + 1))
done
"$PY" - "$TMP" "$OUT" "$DROPS" <<'PYEOF'
import json, re, sys, platform, time
import numpy, scipy, trimesh, shapely, networkx
tmp, out, drops = sys.argv[1], sys.argv[2], int(sys.argv[3])
try:
    import importlib.metadata as md
    pyb = md.version("pybullet")
except Exception:
    pyb = "unknown"
scales = [0.001, 0.0254, 0.0254]
parts = []
for i, scale in enumerate(scales):
    r = json.load(open(f"{tmp}/{i}.json"))
    txt = open(f"{tmp}/{i}.txt").read()
    m = re.search(r"trimesh: (\d+) poses in ([0-9.]+) ms", txt)
    r["scale_to_m"] = scale
    r["command"] = open(f"{tmp}/{i}.cmd").read().strip().replace(tmp + "/", "OUT_DIR/")
    r["trimesh_ms"] = float(m.group(2)) if m else None
    # Best of 10 timings of compute_stable_poses alone (the peer script's single timing
    # includes first-call overheads and is noisy on a shared machine).
    mesh = trimesh.load(r["mesh"], force="mesh"); mesh.apply_scale(scale)
    best = float("inf")
    for _ in range(10):
        t = time.perf_counter(); trimesh.poses.compute_stable_poses(mesh)
        best = min(best, time.perf_counter() - t)
    r["trimesh_best_ms"] = best * 1e3
    r["stdout"] = txt.splitlines()
    parts.append(r)
json.dump({"generated_by": {
    "command": f"DROPS={drops} bash tests/reference/stable_poses_reference.sh",
    "script": "../shared/bench/stable/stable_poses_ref.py",
    "python": platform.python_version(), "trimesh": trimesh.__version__,
    "numpy": numpy.__version__, "scipy": scipy.__version__, "shapely": shapely.__version__,
    "networkx": networkx.__version__, "pybullet": pyb, "drops": drops,
    "notes": "trimesh = compute_stable_poses(n_samples=1, sigma=0) (quasi-static, one pose per hull triangle normal rounded to 1e-3); facets = hull triangles grouped by normal within 0.5 deg, with margin, CoG height, drop-test frequency (pybullet, uniform SO(3) drops, matched to the nearest facet normal within 3 deg) and trimesh probability of poses within 1 deg; trimesh_ms = compute_stable_poses wall time as printed by the peer script; trimesh_best_ms = best of 10 calls of compute_stable_poses on the same mesh (mesh.convex_hull cached after the first)."},
    "parts": parts}, open(out, "w"), indent=1)
print("wrote", out)
PYEOF
rm -rf "$TMP"
