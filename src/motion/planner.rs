//! The planner seam (OMPL's `Planner` and `SpaceInformation`): planners see the space and the
//! validity checkers only, so PRM, RRT-Connect and a direct connection are interchangeable.

use super::problem::{PlannerStatus, ProblemDefinition};
use super::space::StateSpace;
use super::termination::Termination;
use super::validity::{MotionValidator, StateValidityChecker};

/// The space and the checkers of one query.
pub struct SpaceInformation<'a> {
    pub space: &'a dyn StateSpace,
    pub validity: &'a dyn StateValidityChecker,
    pub motion: &'a dyn MotionValidator,
}

impl<'a> SpaceInformation<'a> {
    /// The space with a collision world as both checkers.
    pub fn of_world(
        space: &'a dyn StateSpace,
        world: &'a super::validity::WorldValidity,
    ) -> SpaceInformation<'a> {
        SpaceInformation {
            space,
            validity: world,
            motion: world,
        }
    }

    /// Checks the start and the goals; the status to return when they are unusable, and
    /// otherwise the indices of the usable goals.
    pub fn check_problem(&self, problem: &ProblemDefinition) -> Result<Vec<usize>, PlannerStatus> {
        let state_fault = |q: &crate::kinematics::JointVector| -> Option<String> {
            if !self.space.satisfies_bounds(q) {
                Some(format!("outside the joint limits or not a number: {q:.4?}"))
            } else {
                self.validity.why_invalid(q)
            }
        };
        if let Some(why) = state_fault(&problem.start) {
            return Err(PlannerStatus::InvalidStart(why));
        }
        let mut usable = Vec::new();
        let mut first_fault = None;
        for (i, g) in problem.goals.iter().enumerate() {
            match state_fault(g) {
                None => usable.push(i),
                Some(why) => {
                    first_fault.get_or_insert(format!("goal {i}: {why}"));
                }
            }
        }
        if usable.is_empty() {
            return Err(PlannerStatus::InvalidGoal(
                first_fault.unwrap_or_else(|| "no goal given".into()),
            ));
        }
        Ok(usable)
    }
}

/// A motion planner.
pub trait Planner {
    fn name(&self) -> &'static str;
    /// Solves `problem` before `ptc` says stop.
    fn solve(
        &mut self,
        si: &SpaceInformation,
        problem: &ProblemDefinition,
        ptc: &Termination,
    ) -> PlannerStatus;
    /// Forgets what belongs to the last query (keeps a roadmap).
    fn clear_query(&mut self);
}
