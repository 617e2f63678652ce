//! Motion in joint space (paper 5.6, 6.4-6.5): the time model, the planner seams in the
//! spirit of OMPL (state space, validity and motion checkers, problem, termination, status),
//! the PRM roadmap with lazy online checks and RRT-Connect as its fallback, path smoothing,
//! time-parameterised trajectories, and the last safety gate every trajectory passes.

pub mod cell_roadmap;
mod error;
pub mod gate;
pub mod plan;
pub mod planner;
pub mod precomputed;
pub mod prm;
pub mod problem;
pub mod queries;
pub mod rrt_connect;
pub mod simplify;
pub mod space;
pub mod termination;
pub mod time_model;
pub mod trajectory;
pub mod validity;

pub use error::MotionError;
pub use gate::{GateFault, GateReport, check_trajectory};
pub use plan::{MotionPlan, PlanBudget, ToolMotionFault, plan_motion, plan_tool_motion};
pub use planner::{Planner, SpaceInformation};
pub use prm::{Prm, PrmParams, Roadmap, RoadmapEdge, Verdict};
pub use problem::{JointPath, PlannerStatus, ProblemDefinition};
pub use rrt_connect::{RrtConnect, RrtConnectParams};
pub use simplify::{SimplifyParams, SimplifyReport, path_cost_s, simplify_path};
pub use space::{JointSpace, StateSpace};
pub use termination::Termination;
pub use time_model::{
    JointProfile, SyncedMotion, joint_time_s, motion_time_s, straight_motion_time_s,
};
pub use trajectory::{Piece, Trajectory};
pub use validity::{MotionValidator, StateValidityChecker, WorldValidity};
