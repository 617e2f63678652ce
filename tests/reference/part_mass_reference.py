#!/usr/bin/env python3
"""Reference mass properties and convex hulls of the part meshes, computed with trimesh.

Writes tests/data/part_mass_reference.json, which tests/geometry.rs compares against
pickcell::geometry (the Rust tests read the JSON; they never run Python).

Run from the project root:

    python3 tests/reference/part_mass_reference.py

If trimesh is not importable, the script makes a virtual environment under /tmp/geomref
(`python3 -m venv /tmp/geomref && /tmp/geomref/bin/pip install trimesh numpy scipy`) and
re-runs itself with that interpreter.

Units: the STL files carry none; the scale to metres is given per part (mm: 0.001,
inch: 0.0254), applied to the float32 coordinates as read (converted to float64 first), as the
Rust loader does. Density is 1000 kg/m^3 for all parts, so mass_kg = 1000 * volume_m3.
"""

import json
import os
import platform
import subprocess
import sys

VENV = "/tmp/geomref"
COMMAND = "python3 tests/reference/part_mass_reference.py"
OUT = os.path.join("tests", "data", "part_mass_reference.json")
PARTS = [
    ("data/parts/ring_terminal_m5_6mm2.stl", 0.001),
    ("data/parts/featuretype.STL", 0.0254),
    ("data/parts/idler_riser.STL", 0.0254),
]
DENSITY = 1000.0


def ensure_trimesh():
    try:
        import trimesh  # noqa: F401
        import scipy  # noqa: F401  (trimesh's convex hull uses scipy's qhull)
    except ImportError:
        python = os.path.join(VENV, "bin", "python")
        if os.path.realpath(sys.prefix) == os.path.realpath(VENV):
            raise  # already in the venv: the install failed
        if not os.path.exists(python):
            subprocess.check_call([sys.executable, "-m", "venv", VENV])
        subprocess.check_call([os.path.join(VENV, "bin", "pip"), "install", "-q",
                               "trimesh", "numpy", "scipy"])
        os.execv(python, [python] + sys.argv)


def facet_count(mesh):
    """Planar facets as trimesh groups them: its `facets` lists only groups of 2+ coplanar
    adjacent triangles, so add the triangles that are a facet on their own."""
    in_groups = sum(len(f) for f in mesh.facets)
    return len(mesh.facets) + len(mesh.faces) - in_groups


def part_reference(path, scale):
    import numpy as np
    import trimesh

    raw = trimesh.load_mesh(path, process=False)
    # float32 file values -> float64, then scaled: the same arithmetic as the Rust loader.
    vertices = np.asarray(raw.vertices, dtype=np.float64) * scale
    mesh = trimesh.Trimesh(vertices=vertices, faces=raw.faces, process=True)
    mesh.density = DENSITY
    hull = mesh.convex_hull
    return {
        "file": path,
        "scale_to_m": scale,
        "density_kg_m3": DENSITY,
        "triangles": int(len(mesh.faces)),
        "vertices_after_merge": int(len(mesh.vertices)),
        "watertight": bool(mesh.is_watertight),
        "winding_consistent": bool(mesh.is_winding_consistent),
        "volume_m3": float(mesh.volume),
        "mass_kg": float(mesh.mass),
        "centre_of_gravity_m": [float(x) for x in mesh.center_mass],
        "inertia_about_cog_kg_m2": [[float(x) for x in row] for row in mesh.moment_inertia],
        "aabb_min_m": [float(x) for x in mesh.bounds[0]],
        "aabb_max_m": [float(x) for x in mesh.bounds[1]],
        "hull": {
            "vertices": int(len(hull.vertices)),
            "triangles": int(len(hull.faces)),
            "facets": int(facet_count(hull)),
            "volume_m3": float(hull.volume),
        },
    }


def main():
    ensure_trimesh()
    import numpy
    import scipy
    import trimesh

    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    os.chdir(root)
    result = {
        "generated_by": {
            "command": COMMAND,
            "script": "tests/reference/part_mass_reference.py",
            "python": platform.python_version(),
            "trimesh": trimesh.__version__,
            "numpy": numpy.__version__,
            "scipy": scipy.__version__,
            "notes": "trimesh.load_mesh(process=False), vertices float64 * scale_to_m, "
                     "Trimesh(process=True), density 1000 kg/m^3; moment_inertia is the full "
                     "tensor about center_mass (off-diagonals = -products of inertia); hull = "
                     "mesh.convex_hull (scipy qhull 'QbB Pp Qt'); hull facets = len(facets) + "
                     "triangles in no facet.",
        },
        "parts": [part_reference(p, s) for p, s in PARTS],
    }
    with open(OUT, "w") as f:
        json.dump(result, f, indent=2)
        f.write("\n")
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
