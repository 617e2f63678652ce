//! RRT-Connect (Kuffner and LaValle 2000): two trees, one from the start and one from the
//! goals, each extended towards random samples and then greedily towards the other tree.
//! The single-query fallback when a roadmap cannot connect a query.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::planner::{Planner, SpaceInformation};
use super::problem::{JointPath, PlannerStatus, ProblemDefinition};
use super::termination::Termination;
use crate::kinematics::JointVector;

/// Settings of [`RrtConnect`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RrtConnectParams {
    /// Longest extension, in the space's metric (seconds for the time metric).
    pub range: f64,
    /// Iterations before giving up even if time is left.
    pub max_iterations: usize,
    pub seed: u64,
}

impl Default for RrtConnectParams {
    fn default() -> Self {
        RrtConnectParams {
            // 1.5 s at the paper's 0.2667 rad/s: 0.4 rad of the joint that moves most
            range: 1.5,
            max_iterations: 100_000,
            seed: 1,
        }
    }
}

/// A tree: states and, for each, its parent (`usize::MAX` for a root) and root index.
struct Tree {
    states: Vec<JointVector>,
    parent: Vec<usize>,
}

impl Tree {
    fn new(roots: &[JointVector]) -> Tree {
        Tree {
            states: roots.to_vec(),
            parent: vec![usize::MAX; roots.len()],
        }
    }

    fn nearest(&self, si: &SpaceInformation, q: &JointVector) -> usize {
        let mut best = (0, f64::INFINITY);
        for (i, s) in self.states.iter().enumerate() {
            let d = si.space.distance(s, q);
            if d < best.1 {
                best = (i, d);
            }
        }
        best.0
    }

    /// The states from the root to `i`.
    fn branch(&self, mut i: usize) -> Vec<JointVector> {
        let mut out = vec![self.states[i]];
        while self.parent[i] != usize::MAX {
            i = self.parent[i];
            out.push(self.states[i]);
        }
        out.reverse();
        out
    }

    fn root_of(&self, mut i: usize) -> usize {
        while self.parent[i] != usize::MAX {
            i = self.parent[i];
        }
        i
    }
}

enum Extend {
    Trapped,
    Advanced(usize),
    Reached(usize),
}

/// The RRT-Connect planner.
#[derive(Debug, Clone)]
pub struct RrtConnect {
    pub params: RrtConnectParams,
}

impl RrtConnect {
    pub fn new(params: RrtConnectParams) -> RrtConnect {
        RrtConnect { params }
    }

    fn extend(&self, si: &SpaceInformation, tree: &mut Tree, target: &JointVector) -> Extend {
        let near = tree.nearest(si, target);
        let from = tree.states[near];
        let d = si.space.distance(&from, target);
        let (to, reached) = if d <= self.params.range {
            (*target, true)
        } else {
            (
                si.space.interpolate(&from, target, self.params.range / d),
                false,
            )
        };
        if !si.space.satisfies_bounds(&to) || !si.motion.check_motion(&from, &to) {
            return Extend::Trapped;
        }
        tree.states.push(to);
        tree.parent.push(near);
        let i = tree.states.len() - 1;
        if reached {
            Extend::Reached(i)
        } else {
            Extend::Advanced(i)
        }
    }
}

impl Planner for RrtConnect {
    fn name(&self) -> &'static str {
        "RRT-Connect"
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
        let goals: Vec<JointVector> = usable.iter().map(|&i| problem.goals[i]).collect();
        let mut rng = ChaCha8Rng::seed_from_u64(self.params.seed);
        let mut start_tree = Tree::new(&[problem.start]);
        let mut goal_tree = Tree::new(&goals);
        let mut from_start = true;
        for _ in 0..self.params.max_iterations {
            if ptc.should_stop() {
                break;
            }
            let sample = si.space.sample_uniform(&mut rng);
            let (a, b) = if from_start {
                (&mut start_tree, &mut goal_tree)
            } else {
                (&mut goal_tree, &mut start_tree)
            };
            let new = match self.extend(si, a, &sample) {
                Extend::Trapped => {
                    from_start = !from_start;
                    continue;
                }
                Extend::Advanced(i) | Extend::Reached(i) => i,
            };
            let target = a.states[new];
            // connect: extend b towards the new state until trapped or reached
            loop {
                match self.extend(si, b, &target) {
                    Extend::Advanced(_) => continue,
                    Extend::Trapped => break,
                    Extend::Reached(j) => {
                        let (s, g) = if from_start { (new, j) } else { (j, new) };
                        let mut path: JointPath = start_tree.branch(s);
                        let mut tail = goal_tree.branch(g);
                        tail.reverse();
                        // the meeting state appears at the end of one and the start of the other
                        path.extend(tail.into_iter().skip(1));
                        let goal = usable[goal_tree.root_of(g)];
                        return PlannerStatus::Solved {
                            path,
                            goal,
                            planner: "RRT-Connect",
                        };
                    }
                }
            }
            from_start = !from_start;
        }
        PlannerStatus::Timeout {
            planner: "RRT-Connect",
        }
    }

    fn clear_query(&mut self) {}
}
