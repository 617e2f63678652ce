//! What is asked of a planner and what it answers (OMPL's `ProblemDefinition` and
//! `PlannerStatus`).

use crate::kinematics::JointVector;

/// A path in joint space: straight segments between waypoints.
pub type JointPath = Vec<JointVector>;

/// A planning query.
#[derive(Debug, Clone, PartialEq)]
pub struct ProblemDefinition {
    pub start: JointVector,
    /// Reaching any one of these is a solution (e.g. every collision-free IK branch of GP*).
    pub goals: Vec<JointVector>,
    /// The grasp plan whose part is carried (index into the bundle's plans), if any: the
    /// validity checkers must model it; roadmaps keep edge verdicts per carried part.
    pub carrying: Option<usize>,
}

/// How a planner's answer came about.
#[derive(Debug, Clone, PartialEq)]
pub enum PlannerStatus {
    /// A collision-free path from the start to one of the goals.
    Solved {
        path: JointPath,
        /// Which goal it reaches (index into `goals`).
        goal: usize,
        /// Which planner found it (`PRM`, `RRT-Connect`, `direct`).
        planner: &'static str,
    },
    /// No solution before the termination condition.
    Timeout { planner: &'static str },
    /// The start itself is not valid; the reason names the colliding pair or the limit.
    InvalidStart(String),
    /// No goal is valid; the reason says why for the first.
    InvalidGoal(String),
    /// The planner proved no path exists in its graph and has no fallback.
    Infeasible(String),
}

impl PlannerStatus {
    /// The path when solved.
    pub fn path(&self) -> Option<&JointPath> {
        match self {
            PlannerStatus::Solved { path, .. } => Some(path),
            _ => None,
        }
    }
}
