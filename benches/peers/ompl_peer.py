#!/usr/bin/env python3
"""OMPL's PRM and RRT-Connect (with OMPL's PathSimplifier) on pickcell's planning problem, for
comparison with pickcell's planner (see README.md, "Motion planning: OMPL").

Input: the JSON written by `cargo run --release --example export_planning_scene -- OUT.json`
(the arm's chain, joint limits, the `empty` and `carrying` worlds as convex hulls in link frames
plus obstacle boxes and checked pairs, the margin, a check set, time-model cases, and optionally
the queries).

Steps:
1. Build FK in numpy from the exported chain, FCL objects (`fcl.Convex` hulls, `fcl.Box`
   obstacles) per world, and the validity question "is no checked pair closer than margin_m?"
   (pickcell's `CollisionWorld::first_collision(q, margin) == None`), answered with FCL's
   broadphase distance query as in fcl_peer.py.
2. Verify against the check set: every body's pose within 1e-9 m (and rotation entries within
   1e-9), the same verdict in both worlds, and the port of pickcell's time model on the exported
   cases. Any disagreement stops the run with a message saying which configuration and body.
   (A verdict disagreement where pickcell's clearance is within --borderline-m of the margin is
   reported as borderline and tolerated: FCL's libccd distances are off by up to ~0.02 mm.)
3. OMPL: RealVectorStateSpace(6) with the joint limits, SpaceInformation with the validity
   checker above and OMPL's default DiscreteMotionValidator at a state validity checking
   resolution of --resolution-rad (Euclidean joint-space distance between checked states; it is
   passed to OMPL as a fraction of the space's maximum extent).
4. Planners: PRM (roadmap of --prm-nodes milestones built first with constructRoadmap and timed
   separately, then queried; one roadmap per world and run) and RRT-Connect (a new planner per
   query and run), each followed by PathSimplifier (simplifyMax by default, or simplify within a
   time budget with --simplify SECONDS).
5. Per query, planner and run: solved, planning time, simplification time, waypoints, the
   trajectory duration under pickcell's time model (per segment a synchronised trapezoid, rest to
   rest at each waypoint), and the lower bound min over goals of the straight-line motion time.

Goal sets and PRM: the validity checker is Python. OMPL's PRM::solve adds goal states after the
first one from its solution-checking thread, which needs the GIL for that, while the calling
thread holds the GIL throughout solve: with two goal states solve never returns (ompl 2.0.1). So PRM gets the query reversed: the goal configurations become its start states
(all added in the calling thread) and the start becomes its single goal; the path is reversed
afterwards. The problem is symmetric (straight joint-space edges, a time model that does not
care about direction), so this asks PRM the same question. RRT-Connect takes the goal set as
`GoalStates` directly.

Queries JSON (--queries FILE, or `queries` in the scene): a list, or {"queries": [...]}, of
  {"kind": str, "world": "empty" | "carrying", "start": [6 floats], "goals": [[6 floats], ...]}
(radians, joint order of the chain; optional "name"). Without one, a seeded default set is made
from the check set's free configurations (random pairs in each world, and the task moves
ICP -> GP*, GP* -> PP* carrying the part, PP* -> ICP).
"""

import argparse
import json
import math
import os
import statistics
import sys
import time

import numpy as np

import fcl
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

# ---------------------------------------------------------------------------------------------
# Kinematics


def rot4(axis, angle, out=None):
    """Rotation by `angle` about the unit `axis` (Rodrigues) as a 4x4, written into `out`."""
    x, y, z = axis
    s, c = math.sin(angle), math.cos(angle)
    t = 1.0 - c
    m = np.eye(4) if out is None else out
    m[0, 0] = t * x * x + c
    m[0, 1] = t * x * y - s * z
    m[0, 2] = t * x * z + s * y
    m[1, 0] = t * x * y + s * z
    m[1, 1] = t * y * y + c
    m[1, 2] = t * y * z - s * x
    m[2, 0] = t * x * z - s * y
    m[2, 1] = t * y * z + s * x
    m[2, 2] = t * z * z + c
    return m


class Chain:
    """FK of the exported chain: T_base_child = T_base_parent * origin * Rot(axis, q[joint])."""

    def __init__(self, chain):
        self.links = []
        for i, l in enumerate(chain["links"]):
            parent = int(l["parent"])
            if parent >= i:
                raise ValueError(f"chain link {i} ({l['name']}): parent {parent} does not come before it")
            joint = l["joint"]
            axis = None
            if joint is not None:
                a = np.array(l["axis"], dtype=np.float64)
                axis = tuple(float(v) for v in a / np.linalg.norm(a))
            self.links.append((parent, np.array(l["origin"], dtype=np.float64), joint, axis, np.eye(4)))
        self.names = [l["name"] for l in chain["links"]]

    def link_poses(self, q):
        out = []
        for parent, origin, joint, axis, scratch in self.links:
            t = origin if parent < 0 else out[parent] @ origin
            if joint is not None:
                t = t @ rot4(axis, q[joint], scratch)
            out.append(t)
        return out


# ---------------------------------------------------------------------------------------------
# Collision (FCL), the same question as pickcell's first_collision


class World:
    """FCL objects of one exported world, and two ways to ask FCL the question:
    - `spheres` (default): a bounding sphere per hull (in its link frame) culls, in numpy, every
      checked pair whose sphere-sphere or sphere-box distance is at least the margin (a lower bound
      of the hulls' distance, so nothing is lost); `fcl.distance` decides the rest, body-obstacle
      pairs first, and the first pair under the margin ends the check;
    - `broadphase`: fcl_peer.py's DynamicAABBTree managers (one of its checked obstacles, one of its
      checked bodies, per body) with a callback that stops at the first pair under the margin.
    Both answer the same question; `spheres` is about 2x faster from Python here."""

    def __init__(self, w, chain, margin, checker="spheres"):
        self.chain = chain
        self.margin = margin
        self.body_names = [b["name"] for b in w["bodies"]]
        self.body_links = [int(b["link"]) for b in w["bodies"]]
        self.reach = np.array([b["reach_m_per_rad"] for b in w["bodies"]], dtype=np.float64)
        self.obstacle_names = [o["name"] for o in w["obstacles"]]
        self.bodies = []
        for b in w["bodies"]:
            verts = np.array(b["hull"]["vertices"], dtype=np.float64)
            tris = b["hull"]["triangles"]
            faces = []
            for t in tris:
                faces += [3, int(t[0]), int(t[1]), int(t[2])]
            self.bodies.append(fcl.CollisionObject(fcl.Convex(verts, len(tris), faces), fcl.Transform()))
        self.obstacles = []
        for o in w["obstacles"]:
            m = np.array(o["pose"], dtype=np.float64)
            tf = fcl.Transform(np.ascontiguousarray(m[:3, :3]), np.ascontiguousarray(m[:3, 3]))
            self.obstacles.append(fcl.CollisionObject(fcl.Box(*o["box_size_m"]), tf))
        self.bo = [tuple(p) for p in w["body_obstacle_pairs"]]
        self.bb = [tuple(p) for p in w["body_body_pairs"]]
        self.pair_objects = [(self.bodies[b], self.obstacles[o]) for b, o in self.bo] + [
            (self.bodies[a], self.bodies[b]) for a, b in self.bb
        ]
        self.pair_names = [(self.body_names[b], self.obstacle_names[o]) for b, o in self.bo] + [
            (self.body_names[a], self.body_names[b]) for a, b in self.bb
        ]
        # per body: a manager of its checked obstacles (static) and one of its checked bodies
        self.obstacle_queries = []
        self.body_queries = []
        self.moving_managers = []
        for i in range(len(self.bodies)):
            obs = [self.obstacles[o] for b, o in self.bo if b == i]
            if obs:
                m = fcl.DynamicAABBTreeCollisionManager()
                m.registerObjects(obs)
                m.setup()
                self.obstacle_queries.append((self.bodies[i], m))
            partners = [self.bodies[b] for a, b in self.bb if a == i] + [
                self.bodies[a] for a, b in self.bb if b == i and a > i
            ]
            if partners:
                m = fcl.DynamicAABBTreeCollisionManager()
                m.registerObjects(partners)
                m.setup()
                self.body_queries.append((self.bodies[i], m))
                self.moving_managers.append(m)
        self.req = fcl.DistanceRequest()
        self.res = fcl.DistanceResult(-math.inf)  # never "improved": no result copying
        self.data = fcl.DistanceData(self.req, self.res)
        self.calls = 0
        self.seconds = 0.0
        # bounding spheres for the `spheres` checker
        centres, radii = [], []
        for b in w["bodies"]:
            v = np.array(b["hull"]["vertices"], dtype=np.float64)
            c = 0.5 * (v.min(axis=0) + v.max(axis=0))
            centres.append(c)
            radii.append(float(np.linalg.norm(v - c, axis=1).max()) * (1.0 + 1e-12) + 1e-12)
        self.centres = np.array(centres)
        self.radii = np.array(radii)
        bo = np.array(self.bo, dtype=np.int64).reshape(-1, 2)
        bb = np.array(self.bb, dtype=np.int64).reshape(-1, 2)
        self.bo_b, self.bo_o = bo[:, 0], bo[:, 1]
        self.bb_a, self.bb_b = bb[:, 0], bb[:, 1]
        rot = np.array([np.array(o["pose"], dtype=np.float64)[:3, :3] for o in w["obstacles"]])
        self.bo_rt = np.ascontiguousarray(np.transpose(rot[self.bo_o], (0, 2, 1)))
        self.bo_t = np.array([np.array(o["pose"], dtype=np.float64)[:3, 3] for o in w["obstacles"]])[self.bo_o]
        self.bo_h = 0.5 * np.array([o["box_size_m"] for o in w["obstacles"]], dtype=np.float64)[self.bo_o]
        self.bo_r = self.radii[self.bo_b]
        self.bb_r = self.radii[self.bb_a] + self.radii[self.bb_b]
        self.collides = {"spheres": self.collides_spheres, "broadphase": self.collides_broadphase}[checker]
        self.checker = checker

    def body_poses(self, q):
        links = self.chain.link_poses(q)
        return [links[l] for l in self.body_links]

    def set_pose(self, q):
        links = self.chain.link_poses(q)
        for obj, l in zip(self.bodies, self.body_links):
            m = links[l]
            obj.setTransform(fcl.Transform(np.ascontiguousarray(m[:3, :3]), np.ascontiguousarray(m[:3, 3])))

    def _callback(self, o1, o2, data):
        if fcl.distance(o1, o2, self.req, self.res) < self.margin:
            data.done = True
            return True, 0.0
        return False, self.margin

    def collides_spheres(self, q):
        """True when some checked pair is closer than the margin at q (sphere cull, then FCL)."""
        links = self.chain.link_poses(q)
        poses = [links[l] for l in self.body_links]
        stack = np.array(poses)
        c = np.einsum("bij,bj->bi", stack[:, :3, :3], self.centres) + stack[:, :3, 3]
        p = np.einsum("pij,pj->pi", self.bo_rt, c[self.bo_b] - self.bo_t)
        d_bo = np.linalg.norm(np.maximum(np.abs(p) - self.bo_h, 0.0), axis=1) - self.bo_r
        d_bb = np.linalg.norm(c[self.bb_a] - c[self.bb_b], axis=1) - self.bb_r
        margin = self.margin
        near_bo = np.flatnonzero(d_bo < margin)
        near_bb = np.flatnonzero(d_bb < margin)
        if near_bo.size == 0 and near_bb.size == 0:
            return False
        posed = set()
        bodies = self.bodies

        def place(i):
            if i not in posed:
                m = poses[i]
                bodies[i].setTransform(fcl.Transform(np.ascontiguousarray(m[:3, :3]), np.ascontiguousarray(m[:3, 3])))
                posed.add(i)

        dist, req, res = fcl.distance, self.req, self.res
        for k in near_bo:
            b = int(self.bo_b[k])
            place(b)
            if dist(bodies[b], self.obstacles[int(self.bo_o[k])], req, res) < margin:
                return True
        for k in near_bb:
            a, b = int(self.bb_a[k]), int(self.bb_b[k])
            place(a)
            place(b)
            if dist(bodies[a], bodies[b], req, res) < margin:
                return True
        return False

    def collides_broadphase(self, q):
        """True when some checked pair is closer than the margin at q (FCL's broadphase)."""
        self.set_pose(q)
        data = self.data
        data.done = False
        cb = self._callback
        for obj, m in self.obstacle_queries:
            m.distance(obj, data, cb)
            if data.done:
                return True
        for m in self.moving_managers:
            m.update()
        for obj, m in self.body_queries:
            m.distance(obj, data, cb)
            if data.done:
                return True
        return False

    def closest_pair(self, q):
        """(distance, pair names) of the closest checked pair at q, by fcl.distance on every pair."""
        self.set_pose(q)
        best = (math.inf, None)
        req = fcl.DistanceRequest()
        for (a, b), names in zip(self.pair_objects, self.pair_names):
            d = fcl.distance(a, b, req, fcl.DistanceResult())
            if d < best[0]:
                best = (d, names)
        return best

    def is_valid(self, q):
        t0 = time.perf_counter()
        ok = not self.collides(q)
        self.seconds += time.perf_counter() - t0
        self.calls += 1
        return ok

    def worst_motion_between_checks_m(self, step_rad):
        """How far a point of some body can move between two checked states `step_rad` apart
        (Euclidean in joint space), by the exported per-joint reach bounds (Cauchy-Schwarz)."""
        return float(np.max(np.linalg.norm(self.reach, axis=1)) * step_rad)


# ---------------------------------------------------------------------------------------------
# Time model (port of src/motion/time_model.rs)


def joint_time_s(distance_rad, vmax, amax):
    d = abs(distance_rad)
    if d * amax >= vmax * vmax:
        return d / vmax + vmax / amax
    return 2.0 * math.sqrt(d / amax)


def motion_time_s(q0, q1, limits):
    return max(joint_time_s(q1[j] - q0[j], limits[j]["vmax_rad_s"], limits[j]["amax_rad_s2"]) for j in range(6))


def path_duration_s(waypoints, limits):
    """Stop at every waypoint: the sum of the segments' synchronised trapezoids."""
    return sum(motion_time_s(a, b, limits) for a, b in zip(waypoints, waypoints[1:]))


def lower_bound_s(start, goals, limits):
    """The issue's bound, max_j |dq_j| / vmax_j plus the acceleration time, in the form that
    stays a bound for short moves: the straight-line time, best goal."""
    return min(motion_time_s(start, g, limits) for g in goals)


# ---------------------------------------------------------------------------------------------
# Verification against the check set


def verify(scene, chain, worlds, borderline_m):
    margin = scene["margin_m"]
    report = {"configs": len(scene["check_set"]), "worlds": {}}
    fk_worst = 0.0
    fk_where = None
    problems = []
    for key, world in worlds.items():
        agree = 0
        borderline = []
        for idx, e in enumerate(scene["check_set"]):
            q = e["q"]
            ew = e["worlds"][key]
            for name, got, want in zip(world.body_names, world.body_poses(q), ew["body_poses"]):
                err = float(np.max(np.abs(got[:3, :] - np.array(want, dtype=np.float64)[:3, :])))
                if err > fk_worst:
                    fk_worst, fk_where = err, (key, idx, name)
            ours = world.collides(q)
            if ours == ew["pickcell_collides"]:
                agree += 1
                continue
            d, pair = world.closest_pair(q)
            item = {
                "index": idx,
                "tag": e["tag"],
                "pickcell_collides": ew["pickcell_collides"],
                "pickcell_clearance_m": ew["pickcell_clearance_m"],
                "fcl_min_distance_m": d,
                "fcl_closest_pair": pair,
            }
            if abs(ew["pickcell_clearance_m"] - margin) <= borderline_m:
                borderline.append(item)
            else:
                problems.append(
                    f"world {key}, check configuration {idx} ({e['tag']}, q = {q}): pickcell says "
                    f"{'collides' if ew['pickcell_collides'] else 'free'} (clearance "
                    f"{ew['pickcell_clearance_m'] * 1e3:.4f} mm), FCL says "
                    f"{'collides' if ours else 'free'} (closest {pair} "
                    f"{'penetrating' if d < 0 else f'at {d * 1e3:.4f} mm'})"
                )
        report["worlds"][key] = {
            "verdicts_agree": agree,
            "borderline": borderline,
            "free_pickcell": sum(not e["worlds"][key]["pickcell_collides"] for e in scene["check_set"]),
        }
    report["fk_max_error"] = fk_worst
    report["fk_worst_at"] = fk_where
    if fk_worst > 1e-9:
        problems.insert(0, f"FK: body {fk_where[2]} in world {fk_where[0]} at check configuration "
                        f"{fk_where[1]} is off by {fk_worst:.3e} (> 1e-9)")
    tm_worst = 0.0
    for c in scene.get("time_model_checks", []):
        err = abs(motion_time_s(c["q0"], c["q1"], scene["limits"]) - c["motion_time_s"])
        tm_worst = max(tm_worst, err)
        if err > 1e-12:
            problems.append(f"time model: motion_time_s({c['q0']}, {c['q1']}) is {c['motion_time_s']} in "
                            f"pickcell, {motion_time_s(c['q0'], c['q1'], scene['limits'])} here")
    report["time_model_cases"] = len(scene.get("time_model_checks", []))
    report["time_model_max_error_s"] = tm_worst
    return report, problems


# ---------------------------------------------------------------------------------------------
# Queries


def free_configs(scene, world, tag_prefix):
    return [e["q"] for e in scene["check_set"]
            if e["tag"].startswith(tag_prefix) and not e["worlds"][world]["pickcell_collides"]]


def default_queries(scene, seed, n_random):
    """Random pairs of free check-set configurations in each world, and the cell's task moves."""
    rng = np.random.default_rng(seed)
    out = []
    for world, tag in (("empty", "free_empty"), ("carrying", "free_carrying")):
        pool = free_configs(scene, world, tag)
        for _ in range(n_random):
            i, j = rng.choice(len(pool), size=2, replace=False)
            out.append({"kind": f"random_{world}", "world": world, "start": pool[i], "goals": [pool[j]]})
    icp = free_configs(scene, "empty", "icp")
    places = sorted({e["tag"] for e in scene["check_set"] if e["tag"].startswith("gp_near/")})
    pp_carrying = free_configs(scene, "carrying", "pp_near")
    pp_empty = free_configs(scene, "empty", "pp_near")
    for tag in places:
        gp_empty = free_configs(scene, "empty", tag)
        gp_carrying = free_configs(scene, "carrying", tag)
        if icp and gp_empty:
            out.append({"kind": "icp_to_gp_near", "world": "empty", "name": f"ICP -> GP* {tag}",
                        "start": icp[0], "goals": gp_empty})
        if gp_carrying and pp_carrying:
            out.append({"kind": "gp_near_to_pp_near", "world": "carrying", "name": f"GP* {tag} -> PP*",
                        "start": gp_carrying[0], "goals": pp_carrying})
    for i, q in enumerate(pp_empty):
        if icp:
            out.append({"kind": "pp_near_to_icp", "world": "empty", "name": f"PP* branch {i} -> ICP",
                        "start": q, "goals": icp})
    return out


def load_queries(path, scene):
    if path:
        with open(path) as f:
            doc = json.load(f)
    elif "queries" in scene:
        doc = scene["queries"]
    else:
        return None
    qs = doc["queries"] if isinstance(doc, dict) else doc
    for i, q in enumerate(qs):
        for key in ("kind", "world", "start", "goals"):
            if key not in q:
                raise ValueError(f"query {i} has no '{key}'")
        if q["world"] not in ("empty", "carrying"):
            raise ValueError(f"query {i}: world is '{q['world']}', not 'empty' or 'carrying'")
        if len(q["start"]) != 6 or not q["goals"] or any(len(g) != 6 for g in q["goals"]):
            raise ValueError(f"query {i}: start and every goal need 6 joint values")
    return qs


# ---------------------------------------------------------------------------------------------
# OMPL


class Ompl:
    """Space, SpaceInformation (validity + DiscreteMotionValidator) for one world."""

    def __init__(self, world, limits, resolution_rad):
        self.world = world
        self.space = ob.RealVectorStateSpace(6)
        bounds = ob.RealVectorBounds(6)
        for j, l in enumerate(limits):
            bounds.setLow(j, l["lower_rad"])
            bounds.setHigh(j, l["upper_rad"])
        self.space.setBounds(bounds)
        self.si = ob.SpaceInformation(self.space)
        is_valid = world.is_valid

        def checker(state):
            return is_valid([state[0], state[1], state[2], state[3], state[4], state[5]])

        self._checker = checker  # keep a reference
        self.si.setStateValidityChecker(checker)
        extent = self.space.getMaximumExtent()
        self.resolution_fraction = resolution_rad / extent
        self.si.setStateValidityCheckingResolution(self.resolution_fraction)
        self.si.setup()
        self.extent = extent

    def state(self, q):
        s = self.si.allocState()
        for j in range(6):
            s[j] = float(q[j])
        return s


def path_list(path):
    return [[path.getState(i)[j] for j in range(6)] for i in range(path.getStateCount())]


def simplify(si, path, mode):
    ps = og.PathSimplifier(si)
    t0 = time.perf_counter()
    if mode == "max":
        ps.simplifyMax(path)
    else:
        ps.simplify(path, float(mode))
    return time.perf_counter() - t0


def motion_counts(si):
    mv = si.getMotionValidator()
    return mv.getValidMotionCount(), mv.getInvalidMotionCount()


def run_query(o, planner, pdef, max_time, simplify_mode, reverse, limits, q):
    w = o.world
    calls0, secs0 = w.calls, w.seconds
    mv0 = motion_counts(o.si)
    t0 = time.perf_counter()
    status = planner.solve(max_time)
    plan_s = time.perf_counter() - t0
    mv1 = motion_counts(o.si)
    rec = {
        "status": str(status),
        "solved": bool(pdef.hasExactSolution()),
        "planning_time_s": plan_s,
        "planning_validity_calls": w.calls - calls0,
        "planning_validity_time_s": w.seconds - secs0,
        "planning_motion_checks": (mv1[0] - mv0[0]) + (mv1[1] - mv0[1]),
    }
    if not rec["solved"]:
        return rec
    path = pdef.getSolutionPath()
    if reverse:
        path.reverse()
    raw = path_list(path)
    calls1, secs1 = w.calls, w.seconds
    rec["simplify_time_s"] = simplify(o.si, path, simplify_mode)
    rec["simplify_validity_calls"] = w.calls - calls1
    rec["simplify_validity_time_s"] = w.seconds - secs1
    wp = path_list(path)
    rec.update(
        {
            "waypoints_raw": len(raw),
            "duration_raw_s": path_duration_s(raw, limits),
            "waypoints": len(wp),
            "duration_s": path_duration_s(wp, limits),
            "path_valid_discrete": bool(path.check()),
            "path": wp,
        }
    )
    # which goal was reached (the path ends at one of them)
    end = np.array(wp[-1])
    rec["goal_index"] = int(np.argmin([np.linalg.norm(end - np.array(g)) for g in q["goals"]]))
    return rec


def roadmap_condition(prm, nodes):
    return ob.PlannerTerminationCondition(lambda: prm.milestoneCount() >= nodes)


def run_prm(o, queries, args, limits, run, log):
    prm = og.PRM(o.si)
    prm.setProblemDefinition(ob.ProblemDefinition(o.si))
    prm.setMaxNearestNeighbors(args.prm_k)
    prm.setup()
    calls0, secs0 = o.world.calls, o.world.seconds
    t0 = time.perf_counter()
    prm.constructRoadmap(roadmap_condition(prm, args.prm_nodes))
    build = {
        "construction_time_s": time.perf_counter() - t0,
        "milestones": prm.milestoneCount(),
        "edges": prm.edgeCount(),
        "validity_calls": o.world.calls - calls0,
        "validity_time_s": o.world.seconds - secs0,
    }
    log(f"  PRM roadmap ({o.world_key}, run {run}): {build['milestones']} milestones, {build['edges']} edges "
        f"in {build['construction_time_s']:.1f} s ({build['validity_calls']} validity checks, "
        f"{build['validity_time_s']:.1f} s in them)")
    out = []
    for qi, q in queries:
        prm.clearQuery()
        pdef = ob.ProblemDefinition(o.si)
        for g in q["goals"]:  # reversed query, see the module docs
            pdef.addStartState(o.state(g))
        goal = ob.GoalState(o.si)
        goal.setState(o.state(q["start"]))
        pdef.setGoal(goal)
        prm.setProblemDefinition(pdef)
        rec = run_query(o, prm, pdef, args.max_time, args.simplify, True, limits, q)
        rec.update({"query": qi, "planner": "PRM", "run": run, "roadmap_milestones_after": prm.milestoneCount()})
        out.append(rec)
    return build, out


def run_rrtconnect(o, queries, args, limits, run):
    out = []
    for qi, q in queries:
        planner = og.RRTConnect(o.si)
        pdef = ob.ProblemDefinition(o.si)
        pdef.addStartState(o.state(q["start"]))
        goal = ob.GoalStates(o.si)
        for g in q["goals"]:
            goal.addState(o.state(g))
        pdef.setGoal(goal)
        planner.setProblemDefinition(pdef)
        planner.setup()
        rec = run_query(o, planner, pdef, args.max_time, args.simplify, False, limits, q)
        rec.update({"query": qi, "planner": "RRTConnect", "run": run})
        out.append(rec)
    return out


# ---------------------------------------------------------------------------------------------
# Summary


def pct(xs, p):
    if not xs:
        return float("nan")
    xs = sorted(xs)
    k = (len(xs) - 1) * p / 100.0
    lo, hi = math.floor(k), math.ceil(k)
    return xs[lo] + (xs[hi] - xs[lo]) * (k - lo)


def summarise(results, queries):
    groups = {}
    for r in results:
        q = queries[r["query"]]
        for key in ((r["planner"], q["kind"]), (r["planner"], "all")):
            groups.setdefault(key, []).append(r)
    rows = []
    for (planner, kind), rs in sorted(groups.items()):
        ok = [r for r in rs if r["solved"]]
        rows.append(
            {
                "planner": planner,
                "kind": kind,
                "attempts": len(rs),
                "solved": len(ok),
                "success_rate": len(ok) / len(rs),
                "planning_time_median_s": pct([r["planning_time_s"] for r in ok], 50),
                "planning_time_p99_s": pct([r["planning_time_s"] for r in ok], 99),
                "simplify_time_median_s": pct([r["simplify_time_s"] for r in ok], 50),
                "validity_calls_median": pct([r["planning_validity_calls"] for r in ok], 50),
                "planning_time_outside_validity_median_s": pct(
                    [r["planning_time_s"] - r["planning_validity_time_s"] for r in ok], 50),
                "validity_share_of_planning": (sum(r["planning_validity_time_s"] for r in ok)
                                               / max(1e-12, sum(r["planning_time_s"] for r in ok))),
                "waypoints_mean": statistics.fmean([r["waypoints"] for r in ok]) if ok else float("nan"),
                "duration_mean_s": statistics.fmean([r["duration_s"] for r in ok]) if ok else float("nan"),
                "duration_raw_mean_s": statistics.fmean([r["duration_raw_s"] for r in ok]) if ok else float("nan"),
                "lower_bound_mean_s": statistics.fmean([r["lower_bound_s"] for r in ok]) if ok else float("nan"),
                "duration_ratio_mean": statistics.fmean([r["duration_s"] / r["lower_bound_s"] for r in ok
                                                         if r["lower_bound_s"] > 0]) if ok else float("nan"),
            }
        )
    return rows


def print_summary(rows, builds, out=sys.stdout):
    print("", file=out)
    hdr = (f"{'planner':<10} {'kind':<20} {'solved':>9} {'plan med':>9} {'plan p99':>9} {'simp med':>9} "
           f"{'coll %':>6} {'checks':>7} {'other':>7} {'wp':>5} {'dur mean':>9} {'LB mean':>8} {'dur/LB':>7}")
    print(hdr, file=out)
    print("-" * len(hdr), file=out)
    for r in rows:
        print(
            f"{r['planner']:<10} {r['kind']:<20} {r['solved']:>4}/{r['attempts']:<4} "
            f"{r['planning_time_median_s']:>8.3f}s {r['planning_time_p99_s']:>8.3f}s "
            f"{r['simplify_time_median_s']:>8.3f}s {100 * r['validity_share_of_planning']:>5.0f}% "
            f"{r['validity_calls_median']:>7.0f} {r['planning_time_outside_validity_median_s']:>6.3f}s "
            f"{r['waypoints_mean']:>5.1f} {r['duration_mean_s']:>8.2f}s {r['lower_bound_mean_s']:>7.2f}s "
            f"{r['duration_ratio_mean']:>7.3f}",
            file=out,
        )
    for b in builds:
        print(f"PRM roadmap {b['world']} run {b['run']}: {b['milestones']} milestones, {b['edges']} edges, "
              f"{b['construction_time_s']:.1f} s ({100 * b['validity_time_s'] / b['construction_time_s']:.0f}% "
              f"in validity checks)", file=out)


# ---------------------------------------------------------------------------------------------


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scene", help="JSON from examples/export_planning_scene.rs")
    ap.add_argument("--queries", help="queries JSON (default: the scene's `queries`, else a seeded set)")
    ap.add_argument("--out", default="ompl_results.json", help="results JSON (default %(default)s)")
    ap.add_argument("--planners", default="prm,rrtconnect", help="comma list of prm, rrtconnect")
    ap.add_argument("--max-time", type=float, default=10.0, help="planning time limit per query, s")
    ap.add_argument("--runs", type=int, default=3, help="runs per query and planner (PRM: a new roadmap per run)")
    ap.add_argument("--seed", type=int, default=1, help="OMPL's RNG seed and the default queries' seed")
    ap.add_argument("--prm-nodes", type=int, default=2000, help="PRM roadmap milestones before the queries")
    ap.add_argument("--prm-k", type=int, default=10,
                    help="PRM: connect each new milestone to its k nearest (OMPL's default 10)")
    ap.add_argument("--resolution-rad", type=float, default=0.01,
                    help="DiscreteMotionValidator: joint-space (Euclidean) distance between checked states")
    ap.add_argument("--checker", choices=("spheres", "broadphase"), default="spheres",
                    help="how FCL is asked (see World): sphere cull + fcl.distance, or FCL's broadphase")
    ap.add_argument("--simplify", default="max", help="'max' (simplifyMax) or a time budget in seconds (simplify)")
    ap.add_argument("--random-queries", type=int, default=8, help="default set: random pairs per world")
    ap.add_argument("--borderline-m", type=float, default=1e-4,
                    help="tolerate verdict disagreements where pickcell's clearance is this close to the margin")
    ap.add_argument("--verify-only", action="store_true", help="check FK, verdicts and the time model, then stop")
    ap.add_argument("--no-verify", action="store_true", help="skip the check set (not recommended)")
    ap.add_argument("--quiet", action="store_true")
    args = ap.parse_args()
    if args.simplify != "max":
        float(args.simplify)

    def log(msg):
        if not args.quiet:
            print(msg, flush=True)

    ou.RNG.setSeed(args.seed)  # before any planner exists
    ou.setLogLevel(ou.LOG_WARN)
    with open(args.scene) as f:
        scene = json.load(f)
    if scene.get("format") != "pickcell-planning-scene":
        sys.exit(f"{args.scene}: not a pickcell planning scene (format {scene.get('format')!r})")
    limits = scene["limits"]
    margin = scene["margin_m"]
    chain = Chain(scene["chain"])
    worlds = {}
    for key in ("empty", "carrying"):
        worlds[key] = World(scene["worlds"][key], chain, margin, args.checker)
        worlds[key].world_key = key

    verification = None
    if not args.no_verify:
        t0 = time.perf_counter()
        verification, problems = verify(scene, chain, worlds, args.borderline_m)
        n = verification["configs"]
        log(f"check set: {n} configurations; FK max error {verification['fk_max_error']:.2e} "
            f"(<= 1e-9 required); time model {verification['time_model_cases']} cases, max error "
            f"{verification['time_model_max_error_s']:.1e} s")
        for key, v in verification["worlds"].items():
            log(f"  {key}: verdicts agree {v['verdicts_agree']}/{n} ({v['free_pickcell']} free per pickcell), "
                f"borderline {len(v['borderline'])}")
            for b in v["borderline"]:
                log(f"    borderline: config {b['index']} ({b['tag']}): pickcell clearance "
                    f"{b['pickcell_clearance_m'] * 1e3:.4f} mm, FCL {b['fcl_min_distance_m'] * 1e3:.4f} mm")
        log(f"  ({time.perf_counter() - t0:.1f} s)")
        if problems:
            print("\nThe peer does not agree with pickcell; not timing anything:", file=sys.stderr)
            for p in problems[:20]:
                print("  " + p, file=sys.stderr)
            if len(problems) > 20:
                print(f"  ... and {len(problems) - 20} more", file=sys.stderr)
            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(2)
    if args.verify_only:
        sys.stdout.flush()
        os._exit(0)

    queries = load_queries(args.queries, scene)
    source = args.queries or ("scene" if queries is not None else "default")
    if queries is None:
        queries = default_queries(scene, args.seed, args.random_queries)
    for q in queries:
        q["lower_bound_s"] = lower_bound_s(q["start"], q["goals"], limits)

    omplw = {key: Ompl(w, limits, args.resolution_rad) for key, w in worlds.items()}
    for key, o in omplw.items():
        o.world_key = key
    res_info = {
        "resolution_rad": args.resolution_rad,
        "resolution_fraction_of_extent": omplw["empty"].resolution_fraction,
        "maximum_extent_rad": omplw["empty"].extent,
        "worst_point_motion_between_checks_m": {k: w.worst_motion_between_checks_m(args.resolution_rad)
                                                for k, w in worlds.items()},
    }
    probe = og.RRTConnect(omplw["empty"].si)
    probe.setProblemDefinition(ob.ProblemDefinition(omplw["empty"].si))
    probe.setup()
    res_info["rrtconnect_range_rad"] = probe.getRange()
    log(f"{len(queries)} queries ({source}); DiscreteMotionValidator every {args.resolution_rad} rad "
        f"({res_info['resolution_fraction_of_extent']:.3e} of the extent {res_info['maximum_extent_rad']:.2f} rad): "
        f"a body point can move up to {1e3 * max(res_info['worst_point_motion_between_checks_m'].values()):.1f} mm "
        "between checked states")
    # the validity checker's own cost on free configurations, for reading the times
    w = worlds["empty"]
    free = free_configs(scene, "empty", "free_empty")
    t0 = time.perf_counter()
    for q in free:
        w.collides(q)
    per_check_free_s = (time.perf_counter() - t0) / max(1, len(free))
    log(f"validity check (numpy FK + FCL '{args.checker}' from Python) on free configurations: "
        f"{per_check_free_s * 1e6:.0f} us")

    planners = [p.strip().lower() for p in args.planners.split(",") if p.strip()]
    results, builds = [], []
    for run in range(args.runs):
        for key, o in omplw.items():
            mine = [(i, q) for i, q in enumerate(queries) if q["world"] == key]
            if not mine:
                continue
            if "prm" in planners:
                build, recs = run_prm(o, mine, args, limits, run, log)
                build.update({"world": key, "run": run})
                builds.append(build)
                results += recs
                for r in recs:
                    log_result(log, r, queries)
            if "rrtconnect" in planners:
                recs = run_rrtconnect(o, mine, args, limits, run)
                results += recs
                for r in recs:
                    log_result(log, r, queries)
    for r in results:
        r["lower_bound_s"] = queries[r["query"]]["lower_bound_s"]
        r["kind"] = queries[r["query"]]["kind"]
        r["world"] = queries[r["query"]]["world"]
    rows = summarise(results, queries)
    import importlib.metadata as md

    doc = {
        "scene": os.path.abspath(args.scene),
        "queries_source": source,
        "versions": {p: md.version(p) for p in ("ompl", "python-fcl", "numpy")} | {"python": sys.version.split()[0]},
        "settings": {
            "max_time_s": args.max_time, "runs": args.runs, "seed": args.seed, "prm_nodes": args.prm_nodes,
            "prm_k": args.prm_k,
            "simplify": "simplifyMax" if args.simplify == "max" else f"simplify({float(args.simplify)} s)",
            "motion_validator": "DiscreteMotionValidator (OMPL default)", **res_info,
            "checker": args.checker,
            "validity_check_free_config_s": per_check_free_s,
            "prm_query": "reversed (goal set as start states, start as the goal), path reversed",
        },
        "verification": verification,
        "queries": queries,
        "roadmaps": builds,
        "results": results,
        "summary": rows,
    }
    with open(args.out, "w") as f:
        json.dump(finite(doc), f, allow_nan=False)
    print_summary(rows, builds)
    print(f"\nwrote {args.out}")
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)  # skip nanobind's leak report at interpreter exit


def finite(x):
    """NaN and infinities as null, so that strict JSON readers (serde_json) take the file."""
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, dict):
        return {k: finite(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [finite(v) for v in x]
    return x


def log_result(log, r, queries):
    q = queries[r["query"]]
    if r["solved"]:
        log(f"  {r['planner']:<10} run {r['run']} q{r['query']:<3} {q['kind']:<20} solved in {r['planning_time_s']:.3f} s, "
            f"simplified in {r['simplify_time_s']:.3f} s: {r['waypoints']} waypoints, {r['duration_s']:.2f} s "
            f"(LB {q['lower_bound_s']:.2f} s)")
    else:
        log(f"  {r['planner']:<10} run {r['run']} q{r['query']:<3} {q['kind']:<20} NOT solved ({r['status']}) "
            f"in {r['planning_time_s']:.3f} s")


if __name__ == "__main__":
    main()
