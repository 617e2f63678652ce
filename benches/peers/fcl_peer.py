#!/usr/bin/env python3
"""Runs FCL (python-fcl) on pickcell's collision problem, for comparison with
`cargo bench --bench collision -- check/` (see README.md, "Collision: FCL").

Input: the JSON written by `cargo run --release --example export_collision_scene -- OUT.json N`
(convex hulls of the moving bodies, obstacle boxes, the checked pairs and, per configuration,
every body's T_base_body and pickcell's verdict and clearance).

Question answered per configuration, as pickcell's `first_collision`: "is any checked pair
closer than margin_m?". Geometry: `fcl.Convex` (the exported hull, faces as given) for the
bodies, `fcl.Box` for the obstacles, double precision.

Strategies (all FCL, all answer the same question; `--modes`):
- `pairs`: `fcl.distance` on every checked pair in pickcell's order (body-obstacle pairs, then
  body-body), stopping at the first pair below the margin.
- `broadphase`: `DynamicAABBTreeCollisionManager.distance(query, data, callback)`: per body,
  one manager holding the obstacles it is checked against (static) and one holding the bodies
  it is checked against (updated per configuration); FCL prunes, in C++, every pair whose
  AABBs are at least the callback's running distance apart. The callback returns the margin as
  that running distance, so the pruning is exactly "AABB distance >= margin", and stops the
  traversal at the first pair below the margin. (python-fcl gives a callback no way to tell
  which objects it got, so the filtering to checked pairs is done by the managers' contents.)
  FCL 0.7's CollisionRequest has no security margin (that is hpp-fcl/coal), so `collide`
  cannot answer the question; its distance query is the way.

Agreement: every configuration's verdict (each mode) against `pickcell_collides`, and the
minimum `fcl.distance` over all checked pairs against `pickcell_clearance_m`.

Timing: configurations per second per set, best of --repeat passes over the set, one process,
one thread, transforms prepared as `fcl.Transform` objects beforehand (the FK is pickcell's
side only). Python overhead measured separately: the same loop setting the transforms and
making no query, and the cheapest FCL call (sphere-sphere `fcl.distance`, an empty manager
query, a callback round trip) multiplied by the counted calls per configuration.

With --cxx it also compiles a small C++ driver against FCL's headers (Debian's libfcl-dev
0.7.0, `FCL_CXX=1 bash benches/peers/fcl_setup.sh` installs them) and times the same two
strategies without Python.

Prints one JSON object. Usage:
    bash benches/peers/fcl_setup.sh                      # venv in /tmp/fclpeer
    /tmp/fclpeer/bin/python benches/peers/fcl_peer.py /tmp/collision_scene.json --repeat 5
"""

import argparse
import gc
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time

import fcl
import numpy as np

SOLVERS = {"libccd": fcl.GJKSolverType.GST_LIBCCD, "indep": fcl.GJKSolverType.GST_INDEP}


# ---------------------------------------------------------------------------------------------
# Scene


class World:
    """FCL objects for one exported world, and the managers the broadphase mode uses."""

    def __init__(self, w):
        self.body_names = [b["name"] for b in w["bodies"]]
        self.obstacle_names = [o["name"] for o in w["obstacles"]]
        self.body_geoms = []
        for b in w["bodies"]:
            verts = np.array(b["hull"]["vertices"], dtype=np.float64)
            tris = b["hull"]["triangles"]
            faces = []
            for t in tris:
                faces += [3, int(t[0]), int(t[1]), int(t[2])]
            self.body_geoms.append(fcl.Convex(verts, len(tris), faces))
        self.bodies = [fcl.CollisionObject(g, fcl.Transform()) for g in self.body_geoms]
        self.obstacles = []
        for o in w["obstacles"]:
            m = np.array(o["pose"], dtype=np.float64)
            tf = fcl.Transform(m[:3, :3], m[:3, 3])
            self.obstacles.append(fcl.CollisionObject(fcl.Box(*o["box_size_m"]), tf))
        self.bo = [tuple(p) for p in w["body_obstacle_pairs"]]
        self.bb = [tuple(p) for p in w["body_body_pairs"]]
        # pickcell's order: body-obstacle pairs, then body-body
        self.pair_objects = [(self.bodies[b], self.obstacles[o]) for b, o in self.bo] + [
            (self.bodies[a], self.bodies[b]) for a, b in self.bb
        ]
        self.pair_names = [(self.body_names[b], self.obstacle_names[o]) for b, o in self.bo] + [
            (self.body_names[a], self.body_names[b]) for a, b in self.bb
        ]
        # broadphase: per body, a manager of its checked obstacles and one of its checked bodies
        self.obstacle_queries = []  # (body object, manager)
        self.body_queries = []
        self.moving_managers = []
        self._keep = []
        n = len(self.bodies)
        for i in range(n):
            obs = [self.obstacles[o] for b, o in self.bo if b == i]
            if obs:
                m = fcl.DynamicAABBTreeCollisionManager()
                m.registerObjects(obs)
                m.setup()
                self.obstacle_queries.append((self.bodies[i], m))
            # each body-body pair once: query the lower index against the higher ones
            partners = [self.bodies[b] for a, b in self.bb if a == i] + [
                self.bodies[a] for a, b in self.bb if b == i and a > i
            ]
            if partners:
                m = fcl.DynamicAABBTreeCollisionManager()
                m.registerObjects(partners)
                m.setup()
                self.body_queries.append((self.bodies[i], m))
                self.moving_managers.append(m)


def transforms(configs):
    out = []
    for c in configs:
        tfs = []
        for m in c["body_poses"]:
            m = np.array(m, dtype=np.float64)
            tfs.append(fcl.Transform(np.ascontiguousarray(m[:3, :3]), np.ascontiguousarray(m[:3, 3])))
        out.append(tfs)
    return out


# ---------------------------------------------------------------------------------------------
# The question, per strategy


class Counter:
    def __init__(self):
        self.narrow = 0
        self.callbacks = 0


def make_pairs_check(world, margin, solver, counter=None):
    req = fcl.DistanceRequest(gjk_solver_type=solver)
    res = fcl.DistanceResult(-math.inf)  # never "improved": skips python-fcl's result copying
    dist = fcl.distance
    pairs = world.pair_objects

    if counter is None:

        def check():
            for a, b in pairs:
                if dist(a, b, req, res) < margin:
                    return True
            return False

    else:

        def check():
            for a, b in pairs:
                counter.narrow += 1
                if dist(a, b, req, res) < margin:
                    return True
            return False

    return check


def make_broadphase_check(world, margin, solver, counter=None):
    req = fcl.DistanceRequest(gjk_solver_type=solver)
    res = fcl.DistanceResult(-math.inf)
    dist = fcl.distance
    data = fcl.DistanceData(req, res)
    oq = world.obstacle_queries
    bq = world.body_queries
    moving = world.moving_managers

    if counter is None:

        def callback(o1, o2, data):
            if dist(o1, o2, req, res) < margin:
                data.done = True
                return True, 0.0
            return False, margin

    else:

        def callback(o1, o2, data):
            counter.callbacks += 1
            counter.narrow += 1
            if dist(o1, o2, req, res) < margin:
                data.done = True
                return True, 0.0
            return False, margin

    def check():
        data.done = False
        for obj, m in oq:
            m.distance(obj, data, callback)
            if data.done:
                return True
        for m in moving:
            m.update()
        for obj, m in bq:
            m.distance(obj, data, callback)
            if data.done:
                return True
        return False

    return check


MODES = {"pairs": make_pairs_check, "broadphase": make_broadphase_check}


def set_transforms(world, tfs):
    for obj, tf in zip(world.bodies, tfs):
        obj.setTransform(tf)


# ---------------------------------------------------------------------------------------------
# Agreement


def verify(world, configs, tfs, margin, solvers, modes, tol):
    n = len(configs)
    out = {"configs": n, "pickcell_collides": sum(c["pickcell_collides"] for c in configs)}
    req = {k: fcl.DistanceRequest(gjk_solver_type=s) for k, s in solvers.items()}
    checks = {(m, s): MODES[m](world, margin, SOLVERS[s]) for m in modes for s in solvers}
    verdict_bad = {f"{m}/{s}": [] for (m, s) in checks}
    clearance_bad = {s: [] for s in solvers}
    max_err = {s: 0.0 for s in solvers}
    for i, (c, tf) in enumerate(zip(configs, tfs)):
        set_transforms(world, tf)
        for m in moving_of(world, modes):
            m.update()
        ref = c["pickcell_collides"]
        ref_d = c["pickcell_clearance_m"]
        for s in solvers:
            ds = [fcl.distance(a, b, req[s], fcl.DistanceResult()) for a, b in world.pair_objects]
            k = int(np.argmin(ds))
            d = max(ds[k], 0.0)
            err = abs(d - ref_d)
            max_err[s] = max(max_err[s], err)
            if err > tol:
                clearance_bad[s].append(
                    {"config": i, "fcl_m": d, "pickcell_m": ref_d, "fcl_pair": world.pair_names[k]}
                )
            # pairs where FCL and pickcell's clearance disagree on the side of the margin
            below = [(world.pair_names[j], ds[j]) for j in range(len(ds)) if ds[j] < margin]
            if (len(below) > 0) != ref:
                verdict_bad_entry = {
                    "config": i,
                    "pickcell_collides": ref,
                    "pickcell_clearance_m": ref_d,
                    "fcl_min_m": ds[k],
                    "fcl_pair": world.pair_names[k],
                }
                clearance_bad[s].append(dict(verdict_bad_entry, kind="all-pairs verdict"))
        for (m, s), check in checks.items():
            v = check()
            if v != ref:
                verdict_bad[f"{m}/{s}"].append({"config": i, "fcl": v, "pickcell": ref, "pickcell_clearance_m": ref_d})
    out["verdict_disagreements"] = {k: v[:20] for k, v in verdict_bad.items()}
    out["verdict_disagreement_counts"] = {k: len(v) for k, v in verdict_bad.items()}
    out["clearance_max_abs_err_m"] = max_err
    out["clearance_disagreements"] = {k: v[:20] for k, v in clearance_bad.items()}
    out["clearance_disagreement_counts"] = {k: len(v) for k, v in clearance_bad.items()}
    return out


def moving_of(world, modes):
    return world.moving_managers if "broadphase" in modes else []


# ---------------------------------------------------------------------------------------------
# Timing


def best_of(fn, repeat):
    runs = []
    gc.collect()
    gc.disable()
    try:
        for _ in range(repeat):
            t0 = time.perf_counter()
            fn()
            runs.append(time.perf_counter() - t0)
    finally:
        gc.enable()
    return min(runs), runs


def cheapest_calls(repeat, number=20000):
    """Seconds per call of the cheapest FCL calls through the binding."""
    s1 = fcl.CollisionObject(fcl.Sphere(0.01), fcl.Transform(np.eye(3), np.zeros(3)))
    s2 = fcl.CollisionObject(fcl.Sphere(0.01), fcl.Transform(np.eye(3), np.array([1.0, 0, 0])))
    s3 = fcl.CollisionObject(fcl.Sphere(0.01), fcl.Transform(np.eye(3), np.array([0.05, 0, 0])))
    req = fcl.DistanceRequest()
    res = fcl.DistanceResult(-math.inf)
    far = fcl.DynamicAABBTreeCollisionManager()
    far.registerObjects([s2])
    far.setup()
    near = fcl.DynamicAABBTreeCollisionManager()
    near.registerObjects([s3])
    near.setup()
    data = fcl.DistanceData(req, res)
    margin = 1.0

    def callback(o1, o2, data):
        if fcl.distance(o1, o2, req, res) < 0.0:
            data.done = True
            return True, 0.0
        return False, margin

    def call_distance():
        for _ in range(number):
            fcl.distance(s1, s2, req, res)

    def call_manager_far():
        for _ in range(number):
            far.distance(s1, data, callback)

    def call_manager_near():
        for _ in range(number):
            near.distance(s1, data, callback)

    def call_update():
        for _ in range(number):
            far.update()

    def call_loop():
        for _ in range(number):
            pass

    out = {}
    for name, fn in [
        ("distance_sphere_sphere", call_distance),
        ("manager_query_no_callback", call_manager_far),
        ("manager_query_one_callback", call_manager_near),
        ("manager_update", call_update),
        ("empty_loop", call_loop),
    ]:
        out[name] = best_of(fn, repeat)[0] / number
    out["callback_round_trip"] = out["manager_query_one_callback"] - out["manager_query_no_callback"]
    return out


def time_set(world, tfs, margin, solver, mode, repeat, per_call):
    check = MODES[mode](world, margin, SOLVERS[solver])
    bodies = world.bodies

    def run():
        for tf in tfs:
            for obj, t in zip(bodies, tf):
                obj.setTransform(t)
            check()

    def transforms_only():
        for tf in tfs:
            for obj, t in zip(bodies, tf):
                obj.setTransform(t)

    # count the calls one pass makes (outside the timed passes)
    counter = Counter()
    counting = MODES[mode](world, margin, SOLVERS[solver], counter)
    for tf in tfs:
        for obj, t in zip(bodies, tf):
            obj.setTransform(t)
        counting()
    n = len(tfs)
    best, runs = best_of(run, repeat)
    t_tf, _ = best_of(transforms_only, repeat)
    narrow_per_config = counter.narrow / n
    if mode == "pairs":
        call_overhead = narrow_per_config * (per_call["distance_sphere_sphere"] - per_call["empty_loop"])
    else:
        # upper bound on manager calls: every query of a configuration (early exits make fewer)
        q = len(world.obstacle_queries) + len(world.body_queries)
        call_overhead = (
            counter.callbacks / n * per_call["callback_round_trip"]
            + q * per_call["manager_query_no_callback"]
            + len(world.moving_managers) * per_call["manager_update"]
        )
    per_config = best / n
    transforms_per_config = t_tf / n
    fcl_only = per_config - transforms_per_config - call_overhead
    return {
        "mode": mode,
        "solver": solver,
        "configs_per_s": round(1.0 / per_config, 1),
        "us_per_config": round(per_config * 1e6, 2),
        "runs_us_per_config": [round(r / n * 1e6, 2) for r in runs],
        "set_transforms_us_per_config": round(transforms_per_config * 1e6, 2),
        "binding_call_overhead_us_per_config": round(call_overhead * 1e6, 2),
        "fcl_minus_python_us_per_config": round(fcl_only * 1e6, 2),
        "fcl_minus_python_configs_per_s": round(1.0 / fcl_only, 1) if fcl_only > 0 else None,
        "narrowphase_calls_per_config": round(narrow_per_config, 2),
        "callbacks_per_config": round(counter.callbacks / n, 2) if mode == "broadphase" else None,
    }


# ---------------------------------------------------------------------------------------------


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("scene", help="JSON from examples/export_collision_scene.rs")
    parser.add_argument("--sets", default="uniform,free,press")
    parser.add_argument("--repeat", type=int, default=5, help="passes per set; the best is reported")
    parser.add_argument("--modes", default="pairs,broadphase")
    parser.add_argument("--solvers", default="libccd,indep", help="GJK solvers to verify and time")
    parser.add_argument("--tol", type=float, default=1e-4, help="clearance tolerance, metres")
    parser.add_argument("--limit", type=int, default=0, help="only the first N configurations of each set")
    parser.add_argument("--no-verify", action="store_true")
    parser.add_argument("--no-time", action="store_true")
    parser.add_argument("--cxx", action="store_true", help="also time FCL's C++ directly (needs libfcl-dev)")
    args = parser.parse_args()

    with open(args.scene) as f:
        scene = json.load(f)
    margin = float(scene["margin_m"])
    sets = args.sets.split(",")
    modes = args.modes.split(",")
    solvers = args.solvers.split(",")
    worlds = {k: World(w) for k, w in scene["worlds"].items()}
    if args.limit:
        for s in sets:
            scene["sets"][s]["configs"] = scene["sets"][s]["configs"][: args.limit]

    try:
        from importlib.metadata import version

        fcl_version = version("python-fcl")
    except Exception:  # noqa: BLE001 - informational
        fcl_version = None
    report = {
        "peer": "python-fcl",
        "version": fcl_version,
        "module": fcl.__file__,
        "geometry": "fcl.Convex (bodies), fcl.Box (obstacles)",
        "margin_m": margin,
        "seed": scene.get("seed"),
        "worlds": {
            k: {"bodies": len(w.bodies), "obstacles": len(w.obstacles), "checked_pairs": len(w.pair_objects)}
            for k, w in worlds.items()
        },
    }
    tfs = {s: transforms(scene["sets"][s]["configs"]) for s in sets}
    if not args.no_verify:
        report["agreement"] = {}
        for s in sets:
            world = worlds[scene["sets"][s]["world"]]
            cfgs = scene["sets"][s]["configs"]
            report["agreement"][s] = verify(world, cfgs, tfs[s], margin, {k: SOLVERS[k] for k in solvers}, modes, args.tol)
    if not args.no_time:
        per_call = cheapest_calls(args.repeat)
        report["binding_seconds_per_call"] = {k + "_us": round(v * 1e6, 3) for k, v in per_call.items()}
        report["timing"] = {}
        for s in sets:
            world = worlds[scene["sets"][s]["world"]]
            report["timing"][s] = [
                time_set(world, tfs[s], margin, solver, mode, args.repeat, per_call) for mode in modes for solver in solvers
            ]
    print(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
