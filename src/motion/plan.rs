//! One motion of the cycle, planned end to end: the roadmap query (with its fallback), the
//! smoothing, the time parameterisation (blended through the waypoints when the blended
//! curve keeps the full safety distance, else stopping at each) and the last safety gate. What comes out has either
//! passed the gate or is refused with the gate's reason; it is never handed on otherwise.

use std::time::{Duration, Instant};

use super::gate::{GateFault, GateReport, check_trajectory};
use super::planner::{Planner, SpaceInformation};
use super::prm::{Prm, Roadmap};
use super::problem::{JointPath, PlannerStatus, ProblemDefinition};
use super::simplify::{SimplifyParams, SimplifyReport, path_cost_s, simplify_path};
use super::space::JointSpace;
use super::termination::Termination;
use super::trajectory::Trajectory;
use super::validity::{MotionValidator, WorldValidity};

/// How long each stage may take.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanBudget {
    /// The roadmap query and, when it fails, the single-query fallback.
    pub query: Duration,
    /// Smoothing after a path is found.
    pub smoothing: Duration,
}

impl Default for PlanBudget {
    fn default() -> Self {
        PlanBudget {
            query: Duration::from_millis(500),
            smoothing: Duration::from_millis(3),
        }
    }
}

/// A planned motion and what it took.
#[derive(Debug, Clone)]
pub struct MotionPlan {
    /// The planner's answer (its path is the unsmoothed one).
    pub status: PlannerStatus,
    /// The smoothed path and its trajectory, when solved and passed by the gate.
    pub path: Option<JointPath>,
    pub trajectory: Option<Trajectory>,
    pub smoothing: Option<SimplifyReport>,
    /// The gate's verdict on the trajectory (absent when nothing was solved).
    pub gate: Option<Result<GateReport, GateFault>>,
    /// Whether the trajectory blends through the waypoints (else it stops at each).
    pub blended: bool,
    /// Motion checks (free, not free) made by the query and by the smoothing.
    pub query_checks: (u64, u64),
    pub smoothing_checks: (u64, u64),
    pub query_s: f64,
    pub smoothing_s: f64,
    /// Checking the blended trajectory (when tried) and the gate.
    pub gate_s: f64,
}

impl MotionPlan {
    /// The trajectory to execute: only one that passed the gate.
    pub fn approved(&self) -> Option<&Trajectory> {
        match &self.gate {
            Some(Ok(_)) => self.trajectory.as_ref(),
            _ => None,
        }
    }
}

/// Plans `problem` in `world` over `roadmap`.
pub fn plan_motion(
    roadmap: &Roadmap,
    world: &WorldValidity,
    problem: &ProblemDefinition,
    budget: &PlanBudget,
    smoothing: &SimplifyParams,
) -> MotionPlan {
    let space = JointSpace::new(&roadmap.limits);
    let si = SpaceInformation::of_world(&space, world);
    let started = Instant::now();
    let objects = WorldValidity::new(
        world.world.only_obstacles(crate::grasp::OBJECT_PREFIX),
        world.margin_m,
    );
    let mut prm = Prm::new(roadmap);
    prm.objects_only = Some(&objects);
    let status = prm.solve(&si, problem, &Termination::after(budget.query));
    let query_s = started.elapsed().as_secs_f64();
    let mut plan = MotionPlan {
        status,
        path: None,
        trajectory: None,
        smoothing: None,
        gate: None,
        blended: false,
        query_checks: world.counts(),
        smoothing_checks: (0, 0),
        query_s,
        smoothing_s: 0.0,
        gate_s: 0.0,
    };
    let Some(raw) = plan.status.path() else {
        return plan;
    };
    let mut path = raw.clone();
    let started = Instant::now();
    let report = simplify_path(
        &si,
        &mut path,
        &roadmap.limits,
        smoothing,
        &Termination::after(budget.smoothing),
    );
    plan.smoothing_s = started.elapsed().as_secs_f64();
    let (v, i) = world.counts();
    plan.smoothing_checks = (v - plan.query_checks.0, i - plan.query_checks.1);
    debug_assert!(report.cost_after_s <= path_cost_s(raw, &roadmap.limits) + 1e-9);
    // blend through the waypoints when the blended curve keeps the full safety distance
    // (the planner checked only the straight segments); stop at each waypoint otherwise
    let started = Instant::now();
    let blended = Trajectory::blended(&path, &roadmap.limits);
    let blend_ok = path.len() > 2
        && check_trajectory(
            &blended,
            Some(&problem.start),
            &world.world,
            world.margin_m,
            &roadmap.limits,
        )
        .is_ok();
    let trajectory = if blend_ok {
        plan.blended = true;
        blended
    } else {
        Trajectory::stop_and_go(&path, &roadmap.limits)
    };
    let verdict = check_trajectory(
        &trajectory,
        Some(&problem.start),
        &world.world,
        world.margin_m * 0.5,
        &roadmap.limits,
    );
    plan.gate_s = started.elapsed().as_secs_f64();
    plan.smoothing = Some(report);
    plan.gate = Some(verdict);
    plan.path = Some(path);
    plan.trajectory = Some(trajectory);
    plan
}

/// Why a straight tool motion was not made.
#[derive(Debug, Clone, PartialEq)]
pub enum ToolMotionFault {
    Line(crate::grasp::ToolLineFault),
    Gate(GateFault),
}

impl std::fmt::Display for ToolMotionFault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ToolMotionFault::Line(x) => write!(f, "straight tool motion: {x}"),
            ToolMotionFault::Gate(x) => write!(f, "refused by the safety gate: {x}"),
        }
    }
}

/// A short straight tool motion (GP* -> GP -> GP*, PP* -> PP -> PP*): the flange moves from
/// `t_base_tool0` (where the arm is at `q_start`) by `shift_base_m` with its orientation
/// kept, on `q_start`'s IK branch, sampled every [`crate::grasp::TOOL_LINE_STEP_M`], timed
/// stop-and-go (so it stays on the checked joint segments, tens of micrometres from the line) and
/// passed through the safety gate at `margin_m` (the contact clearance near the table or the
/// fixture).
///
/// # Errors
/// When the line leaves the branch's reach, nears a singularity or a limit, or the gate
/// refuses it.
pub fn plan_tool_motion(
    cell: &crate::cell::Cell,
    world: &crate::cell::CollisionWorld,
    q_start: &crate::kinematics::JointVector,
    t_base_tool0: &nalgebra::Isometry3<f64>,
    shift_base_m: &nalgebra::Vector3<f64>,
    margin_m: f64,
) -> Result<Trajectory, ToolMotionFault> {
    let configs = crate::grasp::tool_line_configs(cell, q_start, t_base_tool0, shift_base_m)
        .map_err(ToolMotionFault::Line)?;
    let trajectory = Trajectory::stop_and_go(&configs, &cell.robot.limits);
    check_trajectory(
        &trajectory,
        Some(q_start),
        world,
        margin_m,
        &cell.robot.limits,
    )
    .map_err(ToolMotionFault::Gate)?;
    Ok(trajectory)
}
