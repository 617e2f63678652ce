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

GJK solver: python-fcl 0.7.0.x declares `DistanceRequestd(bool, bool, GJKSolverType)` while FCL
0.7's constructor is `(bool, bool, S rel_err, S abs_err, S distance_tolerance, GJKSolverType)`,
so `DistanceRequest(gjk_solver_type=...)` lands in `rel_err` and every Python distance query runs
FCL's default libccd GJK (the results are bit-identical with either setting). Hence `--solvers
libccd` by default; the C++ driver below times both solvers.

Agreement: every configuration's verdict (each mode) against `pickcell_collides`, and the
minimum `fcl.distance` over all checked pairs against `pickcell_clearance_m`.

Timing: configurations per second per set, best of --repeat passes over the set, one process,
one thread, transforms prepared as `fcl.Transform` objects beforehand (the FK is pickcell's
side only). Python overhead measured separately: the same loop setting the transforms and
making no query, plus the binding cost of each call made (counted per configuration), taken
from the cheapest FCL calls: sphere-sphere `fcl.distance` (per pair), a query on an empty
manager (per manager query), a single-leaf manager query minus that (per callback round trip:
the Python callback, its object wrappers and its `fcl.distance` call), `update()`.
"FCL minus Python" = total - transforms loop - those call costs.

With --cxx it also compiles a small C++ driver (embedded below) against FCL 0.7.0's headers
(Debian's libfcl-dev; `FCL_CXX=1 bash benches/peers/fcl_setup.sh` installs them) and links it
with the libfcl the wheel bundles (`--cxx-lib wheel`, the same binary the Python numbers use) or
Debian's (`system`). It times the same per-pair strategy, and the natural C++ broadphase: one
DynamicAABBTreeCollisionManager of every solid, self-distance with a callback that filters the
checked pairs by user data and returns the margin as the running distance. In C++ the
GJK solver choice does reach FCL (libccd and FCL's own "indep" GJK are both timed).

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
import tempfile
import time

import fcl
import numpy as np

CXX_DRIVER = r"""
// Times FCL's C++ on pickcell's collision problem (scene text on stdin, see fcl_peer.py).
#include <fcl/fcl.h>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

using S = double;
using Obj = fcl::CollisionObject<S>;

struct Scene {
  double margin;
  int nb, no;
  std::vector<std::shared_ptr<fcl::CollisionGeometry<S>>> body_geoms, obstacle_geoms;
  std::vector<fcl::Transform3<S>> obstacle_tf;
  std::vector<std::pair<int, int>> bo, bb;
  std::vector<std::vector<fcl::Transform3<S>>> configs;
  std::vector<int> pickcell;
};

static double rd() { double v; if (std::scanf("%lf", &v) != 1) { std::fprintf(stderr, "bad input\n"); std::exit(2); } return v; }
static int ri() { int v; if (std::scanf("%d", &v) != 1) { std::fprintf(stderr, "bad input\n"); std::exit(2); } return v; }
static fcl::Transform3<S> rtf() {
  fcl::Transform3<S> t = fcl::Transform3<S>::Identity();
  fcl::Matrix3<S> r; fcl::Vector3<S> p;
  for (int i = 0; i < 3; i++) { for (int j = 0; j < 3; j++) r(i, j) = rd(); p[i] = rd(); }
  t.linear() = r; t.translation() = p;
  return t;
}

static Scene read_scene() {
  Scene s;
  s.margin = rd(); s.nb = ri(); s.no = ri();
  for (int b = 0; b < s.nb; b++) {
    int nv = ri(), nt = ri();
    auto v = std::make_shared<std::vector<fcl::Vector3<S>>>();
    for (int i = 0; i < nv; i++) { double x = rd(), y = rd(), z = rd(); v->emplace_back(x, y, z); }
    auto f = std::make_shared<std::vector<int>>();
    for (int i = 0; i < nt; i++) { f->push_back(3); f->push_back(ri()); f->push_back(ri()); f->push_back(ri()); }
    s.body_geoms.push_back(std::make_shared<fcl::Convex<S>>(v, nt, f));
  }
  for (int o = 0; o < s.no; o++) {
    double x = rd(), y = rd(), z = rd();
    s.obstacle_geoms.push_back(std::make_shared<fcl::Box<S>>(x, y, z));
    s.obstacle_tf.push_back(rtf());
  }
  int n = ri(); for (int i = 0; i < n; i++) { int a = ri(), b = ri(); s.bo.emplace_back(a, b); }
  n = ri(); for (int i = 0; i < n; i++) { int a = ri(), b = ri(); s.bb.emplace_back(a, b); }
  n = ri();
  for (int c = 0; c < n; c++) {
    std::vector<fcl::Transform3<S>> tfs;
    for (int b = 0; b < s.nb; b++) tfs.push_back(rtf());
    s.configs.push_back(tfs);
    s.pickcell.push_back(ri());
  }
  return s;
}

struct Checker {
  const Scene& s;
  fcl::GJKSolverType solver;
  std::vector<std::unique_ptr<Obj>> bodies, obstacles;
  std::vector<std::pair<Obj*, Obj*>> pairs;
  std::vector<char> checked;  // (nb+no)^2, by user-data index
  fcl::DynamicAABBTreeCollisionManager<S> manager;
  fcl::DistanceRequest<S> request;
  long narrow = 0;
  bool hit = false;
  std::vector<int> index;

  Checker(const Scene& scene, fcl::GJKSolverType st) : s(scene), solver(st) {
    int n = s.nb + s.no;
    index.resize(n);
    for (int i = 0; i < n; i++) index[i] = i;
    for (int b = 0; b < s.nb; b++) {
      bodies.emplace_back(new Obj(s.body_geoms[b]));
      bodies.back()->setUserData(&index[b]);
    }
    for (int o = 0; o < s.no; o++) {
      obstacles.emplace_back(new Obj(s.obstacle_geoms[o], s.obstacle_tf[o]));
      obstacles.back()->computeAABB();
      obstacles.back()->setUserData(&index[s.nb + o]);
    }
    checked.assign(n * n, 0);
    for (auto& p : s.bo) {
      pairs.emplace_back(bodies[p.first].get(), obstacles[p.second].get());
      int a = p.first, b = s.nb + p.second;
      checked[a * n + b] = checked[b * n + a] = 1;
    }
    for (auto& p : s.bb) {
      pairs.emplace_back(bodies[p.first].get(), bodies[p.second].get());
      int a = p.first, b = p.second;
      checked[a * n + b] = checked[b * n + a] = 1;
    }
    std::vector<Obj*> all;
    for (auto& o : obstacles) all.push_back(o.get());
    for (auto& b : bodies) all.push_back(b.get());
    manager.registerObjects(all);
    manager.setup();
    request.gjk_solver_type = solver;
  }

  void pose(int c) {
    for (int b = 0; b < s.nb; b++) {
      bodies[b]->setTransform(s.configs[c][b]);
      bodies[b]->computeAABB();
    }
  }

  bool pairs_check() {
    for (auto& p : pairs) {
      fcl::DistanceResult<S> res;
      narrow++;
      if (fcl::distance(p.first, p.second, request, res) < s.margin) return true;
    }
    return false;
  }

  static bool callback(Obj* o1, Obj* o2, void* data, S& dist) {
    auto* self = static_cast<Checker*>(data);
    int a = *static_cast<int*>(o1->getUserData()), b = *static_cast<int*>(o2->getUserData());
    int n = self->s.nb + self->s.no;
    dist = self->s.margin;  // prune every pair whose AABBs are at least the margin apart
    if (!self->checked[a * n + b]) return false;
    fcl::DistanceResult<S> res;
    self->narrow++;
    if (fcl::distance(o1, o2, self->request, res) < self->s.margin) {
      self->hit = true;
      return true;
    }
    return false;
  }

  bool broadphase_check() {
    manager.update();
    hit = false;
    manager.distance(this, callback);
    return hit;
  }

  double clearance() {
    double best = 1e300;
    for (auto& p : pairs) {
      fcl::DistanceResult<S> res;
      double d = fcl::distance(p.first, p.second, request, res);
      best = std::min(best, std::max(d, 0.0));
    }
    return best;
  }
};

int main(int argc, char** argv) {
  const int repeat = argc > 1 ? std::atoi(argv[1]) : 5;
  Scene s = read_scene();
  const int n = (int)s.configs.size();
  std::printf("{");
  const char* sep = "";
  for (auto st : {fcl::GST_LIBCCD, fcl::GST_INDEP}) {
    for (int mode = 0; mode < 2; mode++) {
      Checker ch(s, st);
      auto run = [&](int c) { return mode == 0 ? ch.pairs_check() : ch.broadphase_check(); };
      int disagree = 0;
      ch.narrow = 0;
      for (int c = 0; c < n; c++) { ch.pose(c); if ((int)run(c) != s.pickcell[c]) disagree++; }
      long narrow = ch.narrow;
      double best = 1e300;
      std::vector<double> runs;
      int sink = 0;
      for (int r = 0; r < repeat; r++) {
        auto t0 = std::chrono::steady_clock::now();
        for (int c = 0; c < n; c++) { ch.pose(c); sink += run(c); }
        auto t1 = std::chrono::steady_clock::now();
        double us = std::chrono::duration<double, std::micro>(t1 - t0).count() / n;
        runs.push_back(us);
        best = std::min(best, us);
      }
      std::printf("%s\"%s/%s\": {\"us_per_config_best\": %.3f, \"configs_per_s\": %.1f, \"runs_us\": [", sep,
                  mode == 0 ? "pairs" : "broadphase", st == fcl::GST_LIBCCD ? "libccd" : "indep", best, 1e6 / best);
      for (size_t i = 0; i < runs.size(); i++) std::printf("%s%.3f", i ? ", " : "", runs[i]);
      std::printf("], \"verdict_disagreements\": %d, \"narrowphase_calls_per_config\": %.2f, \"sink\": %d}",
                  disagree, (double)narrow / n, sink);
      sep = ", ";
    }
  }
  std::printf("}\n");
  return 0;
}
"""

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
        for i in range(len(self.bodies)):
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
        self.queries = 0
        self.updates = 0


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

    if counter is None:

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

    else:

        def check():
            data.done = False
            for obj, m in oq:
                counter.queries += 1
                m.distance(obj, data, callback)
                if data.done:
                    return True
            for m in moving:
                counter.updates += 1
                m.update()
            for obj, m in bq:
                counter.queries += 1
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


def reference_distance(a, b):
    """Distance between conv(a) and conv(b) (world-frame vertex arrays), by a plain f64 GJK with
    exact support (linear scan) and exhaustive sub-simplex search: slow, independent of both
    libraries, used only to arbitrate disagreements. Returns (distance, point on a, point on b)."""
    import itertools

    def closest(simplex):
        best = None
        pts = np.array([w for w, _, _ in simplex])
        n = len(pts)
        for k in range(1, n + 1):
            for sub in itertools.combinations(range(n), k):
                p = pts[list(sub)]
                if k == 1:
                    lam = np.ones(1)
                else:
                    kkt = np.zeros((k + 1, k + 1))
                    kkt[:k, :k] = p @ p.T
                    kkt[:k, k] = 1.0
                    kkt[k, :k] = 1.0
                    rhs = np.zeros(k + 1)
                    rhs[k] = 1.0
                    try:
                        lam = np.linalg.solve(kkt, rhs)[:k]
                    except np.linalg.LinAlgError:
                        continue
                    if (lam < -1e-12).any():
                        continue
                x = lam @ p
                if best is None or x @ x < best[0] @ best[0]:
                    best = (x, [simplex[j] for j in sub], lam)
        return best

    w0 = (a[0] - b[0], a[0], b[0])
    simplex = [w0]
    v, lam = w0[0], np.ones(1)
    for _ in range(1000):
        pa = a[np.argmax(a @ -v)]
        pb = b[np.argmax(b @ v)]
        w = pa - pb
        if v @ v - v @ w <= 1e-14 * max(v @ v, 1e-12):
            break
        simplex.append((w, pa, pb))
        v, simplex, lam = closest(simplex)
        if len(simplex) == 4 or v @ v < 1e-24:
            return 0.0, None, None
    pa = sum(l * s[1] for l, s in zip(lam, simplex))
    pb = sum(l * s[2] for l, s in zip(lam, simplex))
    return float(np.linalg.norm(v)), pa, pb


class Reference:
    """World-frame vertices of every body and obstacle, for `reference_distance`."""

    def __init__(self, w):
        self.body_vertices = [np.array(b["hull"]["vertices"], dtype=np.float64) for b in w["bodies"]]
        self.obstacle_points = []
        for o in w["obstacles"]:
            h = np.array(o["box_size_m"]) / 2.0
            corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * h
            m = np.array(o["pose"], dtype=np.float64)
            self.obstacle_points.append(corners @ m[:3, :3].T + m[:3, 3])
        self.pairs = [("o", b, o) for b, o in w["body_obstacle_pairs"]] + [("b", a, b) for a, b in w["body_body_pairs"]]

    def pair_distance(self, k, poses):
        kind, i, j = self.pairs[k]
        ti = np.array(poses[i])
        a = self.body_vertices[i] @ ti[:3, :3].T + ti[:3, 3]
        if kind == "o":
            b = self.obstacle_points[j]
        else:
            tj = np.array(poses[j])
            b = self.body_vertices[j] @ tj[:3, :3].T + tj[:3, 3]
        return reference_distance(a, b)[0]


def verify(world, ref_world, configs, tfs, margin, solvers, modes, tol, arbitrate=True):
    n = len(configs)
    out = {"configs": n, "pickcell_collides": sum(c["pickcell_collides"] for c in configs)}
    req = {k: fcl.DistanceRequest(gjk_solver_type=SOLVERS[k]) for k in solvers}
    checks = {(m, s): MODES[m](world, margin, SOLVERS[s]) for m in modes for s in solvers}
    verdict_counts = {f"{m}/{s}": 0 for (m, s) in checks}
    verdict_cases = []
    clearance_cases = []
    max_err = {s: 0.0 for s in solvers}
    n_bad = {s: 0 for s in solvers}
    for i, (c, tf) in enumerate(zip(configs, tfs)):
        set_transforms(world, tf)
        ref = c["pickcell_collides"]
        ref_d = c["pickcell_clearance_m"]
        case = None
        for s in solvers:
            ds = [fcl.distance(a, b, req[s], fcl.DistanceResult()) for a, b in world.pair_objects]
            k = int(np.argmin(ds))
            d = max(ds[k], 0.0)
            err = abs(d - ref_d)
            max_err[s] = max(max_err[s], err)
            if err > tol:
                n_bad[s] += 1
                if case is None:
                    case = {"config": i, "pickcell_collides": ref, "pickcell_clearance_m": ref_d,
                            "fcl_" + s + "_min_m": d, "fcl_pair": world.pair_names[k], "ds": ds}
        verdicts = {}
        for (m, s), check in checks.items():
            v = check()
            verdicts[f"{m}/{s}"] = v
            if v != ref:
                verdict_counts[f"{m}/{s}"] += 1
        disagree = any(v != ref for v in verdicts.values())
        if disagree:
            s = solvers[0]
            ds = [fcl.distance(a, b, req[s], fcl.DistanceResult()) for a, b in world.pair_objects]
            k = int(np.argmin(ds))
            dcase = {"config": i, "pickcell_collides": ref, "pickcell_clearance_m": ref_d,
                     "fcl_verdicts": verdicts, "fcl_min_m": max(ds[k], 0.0), "fcl_pair": world.pair_names[k], "ds": ds}
            verdict_cases.append(dcase)
        if case is not None:
            clearance_cases.append(case)
    # arbitrate with the independent f64 GJK: on every pair that could be the minimum
    for case in verdict_cases + clearance_cases:
        ds = case.pop("ds")
        if not arbitrate:
            continue
        fmin = min(max(x, 0.0) for x in ds)
        bound = max(fmin, case["pickcell_clearance_m"]) + 1e-3
        best = (math.inf, None, None)
        for k, x in enumerate(ds):
            if x < bound:
                r = ref_world.pair_distance(k, configs[case["config"]]["body_poses"])
                if r < best[0]:
                    best = (r, k, x)
        r, k, x = best
        case["reference_min_m"] = r
        case["reference_pair"] = world.pair_names[k]
        case["fcl_on_that_pair_m"] = max(x, 0.0)
        if "fcl_verdicts" in case:
            # a verdict case: whose verdict differs from the reference's?
            truth = r < margin
            pc_wrong = case["pickcell_collides"] != truth
            fcl_wrong = any(v != truth for v in case["fcl_verdicts"].values())
            if abs(r - margin) < 1e-6:
                case["note"] = "tie: the reference distance is within 1 um of the margin (f32 vs f64)"
        else:
            pc_wrong = abs(case["pickcell_clearance_m"] - r) > tol
            fcl_wrong = abs(fmin - r) > tol
        case["wrong"] = "+".join(w for w, bad in (("pickcell", pc_wrong), ("fcl", fcl_wrong)) if bad) or "neither"
    out["verdict_disagreement_counts"] = verdict_counts
    out["verdict_disagreements"] = verdict_cases
    out["clearance_max_abs_err_m"] = max_err
    out["clearance_disagreement_counts"] = n_bad
    if arbitrate:
        by = {}
        for c in clearance_cases:
            key = c["wrong"] + (" (pickcell low)" if "pickcell" in c["wrong"] and c["pickcell_clearance_m"] < c["reference_min_m"] else "") + (" (pickcell high)" if "pickcell" in c["wrong"] and c["pickcell_clearance_m"] > c["reference_min_m"] else "")
            by[key] = by.get(key, 0) + 1
        out["clearance_disagreements_who_is_wrong"] = by
        over = [c["pickcell_clearance_m"] - c["reference_min_m"] for c in clearance_cases if "pickcell" in c["wrong"]]
        if over:
            out["pickcell_clearance_minus_reference_m"] = {"min": min(over), "max": max(over), "median": float(np.median(over))}
        pairs = {}
        for c in clearance_cases:
            if "pickcell" in c["wrong"]:
                key = " <-> ".join(c["reference_pair"])
                pairs[key] = pairs.get(key, 0) + 1
        out["pickcell_wrong_pairs"] = dict(sorted(pairs.items(), key=lambda kv: -kv[1]))
        fclw = [c for c in clearance_cases if "fcl" in c["wrong"]]
        out["fcl_wrong_cases"] = fclw[:20]
    out["clearance_disagreements_sample"] = sorted(clearance_cases, key=lambda c: -abs(c["pickcell_clearance_m"] - c.get("reference_min_m", c["pickcell_clearance_m"])))[:5]
    return out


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
    """Seconds per call of the cheapest FCL calls through the binding: what a call costs in
    Python beyond FCL's own work (sphere-sphere distance is a few tens of ns in C++)."""
    s1 = fcl.CollisionObject(fcl.Sphere(0.01), fcl.Transform(np.eye(3), np.zeros(3)))
    s2 = fcl.CollisionObject(fcl.Sphere(0.01), fcl.Transform(np.eye(3), np.array([1.0, 0, 0])))
    req = fcl.DistanceRequest()
    res = fcl.DistanceResult(-math.inf)
    empty = fcl.DynamicAABBTreeCollisionManager()
    empty.registerObjects([])
    empty.setup()
    one = fcl.DynamicAABBTreeCollisionManager()
    one.registerObjects([s2])  # a single leaf: FCL always calls the callback on it
    one.setup()
    data = fcl.DistanceData(req, res)
    margin = 0.004

    def callback(o1, o2, data):  # the same shape as the timed callback
        if fcl.distance(o1, o2, req, res) < margin:
            data.done = True
            return True, 0.0
        return False, margin

    def call_distance():
        for _ in range(number):
            fcl.distance(s1, s2, req, res)

    def call_empty_query():
        for _ in range(number):
            empty.distance(s1, data, callback)

    def call_one_callback():
        for _ in range(number):
            one.distance(s1, data, callback)

    def call_update():
        for _ in range(number):
            one.update()

    def call_loop():
        for _ in range(number):
            pass

    out = {}
    for name, fn in [
        ("distance_sphere_sphere", call_distance),
        ("manager_query_empty", call_empty_query),
        ("manager_query_one_callback", call_one_callback),
        ("manager_update", call_update),
        ("empty_loop", call_loop),
    ]:
        out[name] = best_of(fn, repeat)[0] / number
    out["callback_round_trip"] = out["manager_query_one_callback"] - out["manager_query_empty"]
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
        call_overhead = (
            counter.callbacks * per_call["callback_round_trip"]
            + counter.queries * (per_call["manager_query_empty"] - per_call["empty_loop"])
            + counter.updates * per_call["manager_update"]
        ) / n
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
        "manager_queries_per_config": round(counter.queries / n, 2) if mode == "broadphase" else None,
    }


# ---------------------------------------------------------------------------------------------
# FCL's C++ without Python


def scene_text(w, configs, margin):
    out = [repr(margin), str(len(w["bodies"])), str(len(w["obstacles"]))]
    for b in w["bodies"]:
        v, t = b["hull"]["vertices"], b["hull"]["triangles"]
        out.append(f"{len(v)} {len(t)}")
        out += [" ".join(repr(float(x)) for x in p) for p in v]
        out += [" ".join(str(int(i)) for i in tri) for tri in t]

    def tf(m):
        return " ".join(repr(float(m[i][j])) for i in range(3) for j in range(4))

    for o in w["obstacles"]:
        out.append(" ".join(repr(float(x)) for x in o["box_size_m"]))
        out.append(tf(o["pose"]))
    for key in ("body_obstacle_pairs", "body_body_pairs"):
        out.append(str(len(w[key])))
        out += [f"{a} {b}" for a, b in w[key]]
    out.append(str(len(configs)))
    for c in configs:
        out += [tf(m) for m in c["body_poses"]]
        out.append("1" if c["pickcell_collides"] else "0")
    return "\n".join(out) + "\n"


def wheel_libs():
    """The libfcl and libccd that python-fcl's wheel bundles (the ones the Python numbers use)."""
    import glob

    site = os.path.dirname(os.path.dirname(os.path.abspath(fcl.__file__)))
    libdir = os.path.join(site, "python_fcl.libs")
    fcl_so = sorted(glob.glob(os.path.join(libdir, "libfcl*.so*")))
    ccd_so = sorted(glob.glob(os.path.join(libdir, "libccd*.so*")))
    if not fcl_so or not ccd_so:
        return None
    return libdir, fcl_so[0], ccd_so[0]


def time_cxx(scene, sets, repeat, libs):
    cxx = shutil.which("g++") or shutil.which("c++")
    inc = os.environ.get("FCL_INCLUDE", "/usr/include")
    eigen = os.environ.get("EIGEN_INCLUDE", "/usr/include/eigen3")
    if cxx is None or not os.path.exists(os.path.join(inc, "fcl", "fcl.h")) or not os.path.isdir(eigen):
        return {"skipped": "needs g++ and FCL's headers (FCL_CXX=1 bash benches/peers/fcl_setup.sh installs libfcl-dev)"}
    flags = ["-O3", "-DNDEBUG", "-std=c++17"]
    result = {
        "compiler": subprocess.run([cxx, "--version"], capture_output=True, text=True).stdout.splitlines()[0],
        "flags": " ".join(flags),
        "headers": os.path.join(inc, "fcl"),
    }
    try:
        dpkg = subprocess.run(["dpkg-query", "-W", "-f=${Version}", "libfcl-dev"], capture_output=True, text=True)
        result["headers_package"] = "libfcl-dev " + dpkg.stdout.strip() if dpkg.stdout.strip() else None
    except OSError:
        pass
    with tempfile.TemporaryDirectory() as tmp:
        src = os.path.join(tmp, "driver.cpp")
        with open(src, "w") as f:
            f.write(CXX_DRIVER)
        texts = {}
        for name in sets:
            st = scene["sets"][name]
            texts[name] = scene_text(scene["worlds"][st["world"]], st["configs"], float(scene["margin_m"]))
        for lib in libs:
            exe = os.path.join(tmp, "driver_" + lib)
            if lib == "wheel":
                found = wheel_libs()
                if found is None:
                    result[lib] = {"skipped": "no libfcl/libccd in the wheel's python_fcl.libs"}
                    continue
                libdir, fcl_so, ccd_so = found
                link = [fcl_so, ccd_so, f"-Wl,-rpath,{libdir}"]
                where = fcl_so
            else:
                link = ["-lfcl", "-lccd"]
                where = "system libfcl.so (Debian libfcl0.7)"
            subprocess.run([cxx, *flags, f"-I{inc}", f"-I{eigen}", src, "-o", exe, *link], check=True)
            res = {"library": where}
            for name in sets:
                out = subprocess.run([exe, str(repeat)], input=texts[name], capture_output=True, text=True, check=True)
                r = json.loads(out.stdout)
                for v in r.values():
                    v.pop("sink", None)
                res[name] = r
            result[lib] = res
    return result


# ---------------------------------------------------------------------------------------------


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("scene", help="JSON from examples/export_collision_scene.rs")
    parser.add_argument(
        "--sets",
        default="uniform,free,press,press@0.0005",
        help="sets to run; NAME@D keeps NAME's configurations with pickcell clearance >= D metres",
    )
    parser.add_argument("--repeat", type=int, default=5, help="passes per set; the best is reported")
    parser.add_argument("--modes", default="pairs,broadphase")
    parser.add_argument(
        "--solvers",
        default="libccd",
        help="GJK solvers to verify and time (libccd,indep); python-fcl 0.7.0.x passes DistanceRequest's "
        "gjk_solver_type into the C++ rel_err parameter, so 'indep' still runs libccd for distance",
    )
    parser.add_argument("--tol", type=float, default=1e-4, help="clearance tolerance, metres")
    parser.add_argument("--limit", type=int, default=0, help="only the first N configurations of each set")
    parser.add_argument("--no-verify", action="store_true")
    parser.add_argument("--no-time", action="store_true")
    parser.add_argument("--no-arbiter", action="store_true", help="skip the f64 reference GJK on disagreements")
    parser.add_argument("--cxx", action="store_true", help="also time FCL's C++ directly (needs libfcl-dev)")
    parser.add_argument(
        "--cxx-lib",
        default="wheel",
        help="libfcl the C++ driver links: 'wheel' (the one python-fcl bundles), 'system' (Debian's), or both",
    )
    args = parser.parse_args()

    with open(args.scene) as f:
        scene = json.load(f)
    margin = float(scene["margin_m"])
    sets = args.sets.split(",")
    modes = args.modes.split(",")
    solvers = args.solvers.split(",")
    # "press@0.0005": the press configurations pickcell finds at least 0.5 mm clear, as the
    # criterion bench filters its press inputs (is_free at the cell's 0.5 mm contact clearance)
    for name in sets:
        if "@" in name and name not in scene["sets"]:
            base, at = name.split("@")
            st = scene["sets"][base]
            scene["sets"][name] = {
                "world": st["world"],
                "configs": [c for c in st["configs"] if c["pickcell_clearance_m"] >= float(at)],
            }
    worlds = {k: World(w) for k, w in scene["worlds"].items()}
    refs = {k: Reference(w) for k, w in scene["worlds"].items()}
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
            report["agreement"][s] = verify(
                world, refs[scene["sets"][s]["world"]], cfgs, tfs[s], margin, solvers, modes, args.tol, not args.no_arbiter
            )
    if not args.no_time:
        per_call = cheapest_calls(args.repeat)
        report["binding_seconds_per_call"] = {k + "_us": round(v * 1e6, 3) for k, v in per_call.items()}
        report["timing"] = {}
        for s in sets:
            world = worlds[scene["sets"][s]["world"]]
            report["timing"][s] = [
                time_set(world, tfs[s], margin, solver, mode, args.repeat, per_call) for mode in modes for solver in solvers
            ]
    if args.cxx:
        report["cxx_direct"] = time_cxx(scene, sets, args.repeat, args.cxx_lib.split(","))
    print(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
