//! When a planner must stop (OMPL's `PlannerTerminationCondition`): deadlines and budgets
//! that combine with `or` and `and`.

use std::time::{Duration, Instant};

/// A condition polled by planners between steps.
#[derive(Debug, Clone)]
pub enum Termination {
    /// Never stops by itself (use with an iteration budget inside the planner).
    Never,
    /// Stops at this instant.
    Deadline(Instant),
    /// Stops when either stops.
    Or(Box<Termination>, Box<Termination>),
    /// Stops when both stop.
    And(Box<Termination>, Box<Termination>),
}

impl Termination {
    /// Stops `budget` from now.
    pub fn after(budget: Duration) -> Termination {
        Termination::Deadline(Instant::now() + budget)
    }

    pub fn or(self, other: Termination) -> Termination {
        Termination::Or(Box::new(self), Box::new(other))
    }

    pub fn and(self, other: Termination) -> Termination {
        Termination::And(Box::new(self), Box::new(other))
    }

    /// Whether the planner must stop now.
    pub fn should_stop(&self) -> bool {
        match self {
            Termination::Never => false,
            Termination::Deadline(t) => Instant::now() >= *t,
            Termination::Or(a, b) => a.should_stop() || b.should_stop(),
            Termination::And(a, b) => a.should_stop() && b.should_stop(),
        }
    }

    /// The time left until the earliest deadline that alone would stop it (`None`: none).
    pub fn remaining(&self) -> Option<Duration> {
        match self {
            Termination::Never => None,
            Termination::Deadline(t) => Some(t.saturating_duration_since(Instant::now())),
            Termination::Or(a, b) => match (a.remaining(), b.remaining()) {
                (Some(x), Some(y)) => Some(x.min(y)),
                (x, None) => x,
                (None, y) => y,
            },
            Termination::And(a, b) => match (a.remaining(), b.remaining()) {
                (Some(x), Some(y)) => Some(x.max(y)),
                _ => None,
            },
        }
    }
}
