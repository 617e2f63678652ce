//! The probabilistic roadmap (paper 5.6, Kavraki et al. 1996; OMPL's `PRM`): built offline,
//! kept between queries, searched online with A* under the time metric.
//!
//! **Edges are checked eagerly offline, lazily online.** Building the roadmap checks every
//! edge against the static cell once for each world the cell knows in advance (empty-handed,
//! and carrying the part of each grasp plan) and stores the verdicts. Online, the world also
//! holds the parts on the table, so the verdicts say only which edges are surely blocked: A*
//! skips those, and the edges of the path it finds are checked against the current world,
//! the blocked ones dropped for this query, until a path holds (lazy PRM, Bohlin and Kavraki
//! 2000). A query thus costs a handful of motion checks, not thousands.

use std::collections::BinaryHeap;

use serde::{Deserialize, Serialize};

use super::planner::{Planner, SpaceInformation};
use super::problem::{JointPath, PlannerStatus, ProblemDefinition};
use super::rrt_connect::{RrtConnect, RrtConnectParams};
use super::termination::Termination;
use super::time_model::straight_motion_time_s as motion_time_s;
use crate::cell::JointLimits;
use crate::kinematics::JointVector;

/// Roadmap nodes tried as neighbours of a query's start and of each goal.
const QUERY_NEIGHBOURS: usize = 10;

/// How a roadmap is built.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PrmParams {
    /// Valid configurations sampled (the paper: 2000).
    pub nodes: usize,
    /// Nearest neighbours each node is joined to (the paper: 5).
    pub neighbours: usize,
    pub seed: u64,
}

impl Default for PrmParams {
    fn default() -> Self {
        PrmParams {
            nodes: 2000,
            neighbours: 5,
            seed: 1,
        }
    }
}

/// What is known of an edge in one world.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Verdict {
    Unknown,
    Free,
    Blocked,
}

/// An edge between two roadmap nodes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RoadmapEdge {
    pub a: u32,
    pub b: u32,
    /// The straight motion's time under the trapezoid model, seconds.
    pub cost_s: f64,
    /// Per world (0: empty-handed, 1 + i: carrying the part of grasp plan i).
    pub verdicts: Vec<Verdict>,
}

/// The roadmap: valid configurations and the straight motions between them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Roadmap {
    pub params: PrmParams,
    pub nodes: Vec<JointVector>,
    pub edges: Vec<RoadmapEdge>,
    /// Worlds the verdicts are for.
    pub worlds: usize,
    /// Per node, the indices of its edges (rebuilt by [`Roadmap::reindex`] after loading).
    #[serde(skip)]
    adjacency: Vec<Vec<u32>>,
    pub limits: [JointLimits; 6],
}

impl Roadmap {
    /// An empty roadmap for `worlds` worlds.
    pub fn new(params: PrmParams, limits: &[JointLimits; 6], worlds: usize) -> Roadmap {
        Roadmap {
            params,
            nodes: Vec::new(),
            edges: Vec::new(),
            worlds: worlds.max(1),
            adjacency: Vec::new(),
            limits: limits.clone(),
        }
    }

    /// Samples valid nodes (after `seeds`, which are added first if valid) and joins each
    /// to its nearest neighbours; verdicts stay unknown. `progress(done, total)` counts nodes.
    pub fn sample(
        &mut self,
        si: &SpaceInformation,
        seeds: &[JointVector],
        progress: &mut dyn FnMut(usize, usize),
    ) {
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(self.params.seed);
        let target = self.params.nodes;
        for q in seeds {
            if self.nodes.len() < target && si.space.satisfies_bounds(q) && si.validity.is_valid(q)
            {
                self.add_node(*q);
            }
        }
        let mut tries = 0usize;
        while self.nodes.len() < target && tries < target * 1000 {
            tries += 1;
            let q = si.space.sample_uniform(&mut rng);
            if si.validity.is_valid(&q) {
                self.add_node(q);
                progress(self.nodes.len(), target);
            }
        }
        let k = self.params.neighbours;
        for i in 0..self.nodes.len() {
            for j in self.nearest(si, &self.nodes[i], k + 1) {
                if j != i {
                    self.add_edge(i, j);
                }
            }
        }
    }

    /// Checks every edge with unknown verdict in `world` with `si.motion`; returns the
    /// number found free. `progress(done, total)` counts edges.
    pub fn check_edges(
        &mut self,
        si: &SpaceInformation,
        world: usize,
        progress: &mut dyn FnMut(usize, usize),
    ) -> usize {
        let total = self.edges.len();
        let mut free = 0;
        for (i, e) in self.edges.iter_mut().enumerate() {
            if e.verdicts[world] == Verdict::Unknown {
                let (a, b) = (&self.nodes[e.a as usize], &self.nodes[e.b as usize]);
                e.verdicts[world] = if si.motion.check_motion(a, b) {
                    Verdict::Free
                } else {
                    Verdict::Blocked
                };
            }
            free += usize::from(e.verdicts[world] == Verdict::Free);
            if i % 64 == 0 || i + 1 == total {
                progress(i + 1, total);
            }
        }
        free
    }

    /// Adds a path known to be free in `world` (its waypoints as nodes, consecutive ones
    /// joined with the verdict free), each new node also joined to its nearest neighbours.
    pub fn add_path(&mut self, si: &SpaceInformation, path: &[JointVector], world: usize) {
        let mut prev: Option<usize> = None;
        for q in path {
            let i = self.add_node(*q);
            let near = self.nearest(si, q, self.params.neighbours + 1);
            for j in near {
                if j != i {
                    self.add_edge(i, j);
                }
            }
            if let Some(p) = prev {
                let e = self.add_edge(p, i);
                self.edges[e].verdicts[world] = Verdict::Free;
            }
            prev = Some(i);
        }
    }

    /// The number of nodes joined to at least one edge free in `world`, and the number of
    /// connected components of the free edges of `world` (for reports).
    pub fn connectivity(&self, world: usize) -> (usize, usize) {
        let n = self.nodes.len();
        let mut parent: Vec<usize> = (0..n).collect();
        fn find(p: &mut [usize], mut i: usize) -> usize {
            while p[i] != i {
                p[i] = p[p[i]];
                i = p[i];
            }
            i
        }
        let mut joined = vec![false; n];
        for e in &self.edges {
            if e.verdicts[world] == Verdict::Free {
                let (a, b) = (e.a as usize, e.b as usize);
                joined[a] = true;
                joined[b] = true;
                let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
                parent[ra] = rb;
            }
        }
        let mut roots = std::collections::HashSet::new();
        for (i, j) in joined.iter().enumerate() {
            if *j {
                roots.insert(find(&mut parent, i));
            }
        }
        (joined.iter().filter(|j| **j).count(), roots.len())
    }

    fn add_node(&mut self, q: JointVector) -> usize {
        self.nodes.push(q);
        self.adjacency.push(Vec::new());
        self.nodes.len() - 1
    }

    /// Joins `a` and `b` (once); returns the edge's index.
    fn add_edge(&mut self, a: usize, b: usize) -> usize {
        if let Some(&e) = self.adjacency[a]
            .iter()
            .find(|&&e| self.other(e as usize, a) == b)
        {
            return e as usize;
        }
        let cost_s = motion_time_s(&self.nodes[a], &self.nodes[b], &self.limits);
        self.edges.push(RoadmapEdge {
            a: a as u32,
            b: b as u32,
            cost_s,
            verdicts: vec![Verdict::Unknown; self.worlds],
        });
        let e = (self.edges.len() - 1) as u32;
        self.adjacency[a].push(e);
        self.adjacency[b].push(e);
        e as usize
    }

    fn other(&self, edge: usize, node: usize) -> usize {
        let e = &self.edges[edge];
        if e.a as usize == node {
            e.b as usize
        } else {
            e.a as usize
        }
    }

    /// The `k` nodes nearest to `q` in the space's metric (linear scan: a few thousand nodes
    /// take microseconds).
    pub fn nearest(&self, si: &SpaceInformation, q: &JointVector, k: usize) -> Vec<usize> {
        let mut d: Vec<(f64, usize)> = self
            .nodes
            .iter()
            .enumerate()
            .map(|(i, n)| (si.space.distance(n, q), i))
            .collect();
        let k = k.min(d.len());
        if k == 0 {
            return Vec::new();
        }
        d.select_nth_unstable_by(k - 1, |a, b| a.0.total_cmp(&b.0));
        d.truncate(k);
        d.sort_by(|a, b| a.0.total_cmp(&b.0));
        d.into_iter().map(|(_, i)| i).collect()
    }

    /// Rebuilds the adjacency lists (after deserialising).
    pub fn reindex(&mut self) {
        self.adjacency = vec![Vec::new(); self.nodes.len()];
        for (i, e) in self.edges.iter().enumerate() {
            if (e.a as usize) < self.nodes.len() && (e.b as usize) < self.nodes.len() {
                self.adjacency[e.a as usize].push(i as u32);
                self.adjacency[e.b as usize].push(i as u32);
            }
        }
    }
}

/// Per-query state: the extra nodes (start, goals) and edges, and what was learnt.
#[derive(Debug, Clone, Default)]
struct QueryGraph {
    /// Roadmap nodes first (implicit), then `extra` nodes.
    extra: Vec<JointVector>,
    /// Extra edges: (a, b, cost), node indices in the combined numbering.
    extra_edges: Vec<(usize, usize, f64)>,
    extra_adjacency: Vec<Vec<usize>>,
}

/// The PRM planner over a roadmap, with RRT-Connect as fallback.
pub struct Prm<'r> {
    pub roadmap: &'r Roadmap,
    pub fallback: Option<RrtConnectParams>,
    /// When the query's world is the roadmap's world of the problem plus some objects, a
    /// validator of the motions against those objects alone: roadmap edges known free are then
    /// checked only against them. (The safety gate re-checks the result against everything.)
    pub objects_only: Option<&'r dyn super::validity::MotionValidator>,
}

impl<'r> Prm<'r> {
    pub fn new(roadmap: &'r Roadmap) -> Prm<'r> {
        Prm {
            roadmap,
            fallback: Some(RrtConnectParams::default()),
            objects_only: None,
        }
    }

    fn world_of(&self, problem: &ProblemDefinition) -> usize {
        problem
            .carrying
            .map_or(0, |p| (p + 1).min(self.roadmap.worlds - 1))
    }

    /// Lazy A*: the cheapest path not using a known-blocked edge; its edges checked in
    /// order; repeated while edges turn out blocked.
    fn lazy_search(
        &self,
        si: &SpaceInformation,
        problem: &ProblemDefinition,
        goals: &[usize],
        ptc: &Termination,
    ) -> Option<(JointPath, usize)> {
        let rm = self.roadmap;
        let world = self.world_of(problem);
        let n = rm.nodes.len();
        let mut g = QueryGraph::default();
        let start = n;
        g.extra.push(problem.start);
        let goal_nodes: Vec<usize> = goals
            .iter()
            .map(|&i| {
                g.extra.push(problem.goals[i]);
                n + g.extra.len() - 1
            })
            .collect();
        g.extra_adjacency = vec![Vec::new(); g.extra.len()];
        let node = |g: &QueryGraph, i: usize| -> JointVector {
            if i < n { rm.nodes[i] } else { g.extra[i - n] }
        };
        let add = |g: &mut QueryGraph, a: usize, b: usize| {
            let cost = motion_time_s(&node(g, a), &node(g, b), &rm.limits);
            g.extra_edges.push((a, b, cost));
            let id = g.extra_edges.len() - 1;
            for x in [a, b] {
                if x >= n {
                    g.extra_adjacency[x - n].push(id);
                }
            }
            id
        };
        // start and goals: to each other, and to their nearest roadmap nodes
        let mut extra_of_node: Vec<Vec<usize>> = vec![Vec::new(); n];
        for &gn in &goal_nodes {
            add(&mut g, start, gn);
        }
        for &x in std::iter::once(&start).chain(&goal_nodes) {
            for j in rm.nearest(si, &node(&g, x), QUERY_NEIGHBOURS) {
                let id = add(&mut g, x, j);
                extra_of_node[j].push(id);
            }
        }
        // what this query learns of each edge (roadmap edges first, then the extra ones)
        let n_edges = rm.edges.len() + g.extra_edges.len();
        let mut blocked = vec![false; n_edges];
        let mut checked_free = vec![false; n_edges];
        let edges_of =
            |g: &QueryGraph, blocked: &[bool], i: usize, out: &mut Vec<(usize, usize, f64)>| {
                // (edge id in the combined numbering, other node, cost)
                out.clear();
                let extra = |x: usize, out: &mut Vec<(usize, usize, f64)>| {
                    let (a, b, c) = g.extra_edges[x];
                    let id = rm.edges.len() + x;
                    if !blocked[id] {
                        out.push((id, if a == i { b } else { a }, c));
                    }
                };
                if i < n {
                    for &e in &rm.adjacency[i] {
                        let e = e as usize;
                        if rm.edges[e].verdicts[world] != Verdict::Blocked && !blocked[e] {
                            out.push((e, rm.other(e, i), rm.edges[e].cost_s));
                        }
                    }
                    for &x in &extra_of_node[i] {
                        extra(x, out);
                    }
                } else {
                    for &x in &g.extra_adjacency[i - n] {
                        extra(x, out);
                    }
                }
            };
        // the heuristic of every node, once per query
        let h: Vec<f64> = (0..n + g.extra.len())
            .map(|i| {
                let q = node(&g, i);
                goal_nodes
                    .iter()
                    .map(|&gn| si.space.distance(&q, &node(&g, gn)))
                    .fold(f64::INFINITY, f64::min)
            })
            .collect();
        loop {
            if ptc.should_stop() {
                return None;
            }
            let path = astar(
                n + g.extra.len(),
                start,
                &goal_nodes,
                |i, out| edges_of(&g, &blocked, i, out),
                |i| h[i],
            )?;
            // check the path's edges, those the roadmap knows nothing of first (the links to
            // the start and the goals, the likeliest to be blocked), then the others in order
            let mut order: Vec<&(usize, usize, usize)> = path.edges.iter().collect();
            order.sort_by_key(|(e, _, _)| {
                *e < rm.edges.len() && rm.edges[*e].verdicts[world] == Verdict::Free
            });
            let mut ok = true;
            for (e, a, b) in order {
                if checked_free[*e] {
                    continue;
                }
                let known_free =
                    *e < rm.edges.len() && rm.edges[*e].verdicts[world] == Verdict::Free;
                let validator = match self.objects_only {
                    Some(v) if known_free => v,
                    _ => si.motion,
                };
                if validator.check_motion(&node(&g, *a), &node(&g, *b)) {
                    checked_free[*e] = true;
                } else {
                    blocked[*e] = true;
                    ok = false;
                    break;
                }
            }
            if ok {
                let states: JointPath = path.nodes.iter().map(|&i| node(&g, i)).collect();
                let goal_node = *path.nodes.last().unwrap_or(&start);
                let goal = goal_nodes
                    .iter()
                    .position(|&gn| gn == goal_node)
                    .map_or(goals[0], |k| goals[k]);
                return Some((states, goal));
            }
        }
    }
}

impl Planner for Prm<'_> {
    fn name(&self) -> &'static str {
        "PRM"
    }

    fn solve(
        &mut self,
        si: &SpaceInformation,
        problem: &ProblemDefinition,
        ptc: &Termination,
    ) -> PlannerStatus {
        let usable = match si.check_problem(problem) {
            Ok(u) => u,
            Err(status) => return status,
        };
        if let Some((path, goal)) = self.lazy_search(si, problem, &usable, ptc) {
            let planner = if path.len() == 2 { "direct" } else { "PRM" };
            return PlannerStatus::Solved {
                path,
                goal,
                planner,
            };
        }
        match self.fallback {
            Some(params) if !ptc.should_stop() => RrtConnect::new(params).solve(si, problem, ptc),
            Some(_) => PlannerStatus::Timeout { planner: "PRM" },
            None => PlannerStatus::Infeasible(
                "the roadmap does not connect the start to any goal".into(),
            ),
        }
    }

    fn clear_query(&mut self) {}
}

/// A path found by [`astar`]: its nodes and, per step, (edge id, from, to).
struct AstarPath {
    nodes: Vec<usize>,
    edges: Vec<(usize, usize, usize)>,
}

#[derive(PartialEq)]
struct Open {
    f: f64,
    node: usize,
}
impl Eq for Open {}
impl PartialOrd for Open {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Open {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        // a min-heap on f
        other.f.total_cmp(&self.f)
    }
}

/// A* from `start` to any of `goals` over `n` nodes; `edges(i)` gives (edge id, neighbour,
/// cost), `h(i)` an admissible estimate of the cost to the nearest goal.
fn astar(
    n: usize,
    start: usize,
    goals: &[usize],
    mut edges: impl FnMut(usize, &mut Vec<(usize, usize, f64)>),
    h: impl Fn(usize) -> f64,
) -> Option<AstarPath> {
    let mut g = vec![f64::INFINITY; n];
    let mut came: Vec<Option<(usize, usize)>> = vec![None; n];
    let mut closed = vec![false; n];
    let mut open = BinaryHeap::new();
    let mut buffer = Vec::new();
    g[start] = 0.0;
    open.push(Open {
        f: h(start),
        node: start,
    });
    while let Some(Open { node, .. }) = open.pop() {
        if closed[node] {
            continue;
        }
        if goals.contains(&node) {
            let mut nodes = vec![node];
            let mut steps = Vec::new();
            let mut at = node;
            while let Some((prev, e)) = came[at] {
                steps.push((e, prev, at));
                nodes.push(prev);
                at = prev;
            }
            nodes.reverse();
            steps.reverse();
            return Some(AstarPath {
                nodes,
                edges: steps,
            });
        }
        closed[node] = true;
        edges(node, &mut buffer);
        for &(e, other, cost) in &buffer {
            let tentative = g[node] + cost;
            if tentative < g[other] {
                g[other] = tentative;
                came[other] = Some((node, e));
                open.push(Open {
                    f: tentative + h(other),
                    node: other,
                });
            }
        }
    }
    None
}
